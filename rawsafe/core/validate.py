"""Input validation at the boundary: shapes, finiteness, ranges.  Raise InvalidArgument."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import InvalidArgument
from ..tolerances import MAX_COEFFICIENT, MAX_COORDINATE_M


def as_points(value: object, field: str, *, allow_empty: bool = True, unique: bool = True) -> np.ndarray:
    """Return ``value`` as a read-only float array of shape (n, 2), validated."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:   # OverflowError: an int or Fraction past the doubles
        raise InvalidArgument(field, f"cannot be read as an (n, 2) array of doubles ({exc})") from None
    if arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.ndim == 1 and arr.shape[0] == 2:
        arr = arr.reshape(1, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidArgument(field, f"must have shape (n, 2), got {arr.shape}")
    if not allow_empty and arr.shape[0] == 0:
        raise InvalidArgument(field, "must not be empty")
    check_finite(arr, field)
    big = np.abs(arr) > MAX_COORDINATE_M
    if big.any():
        i = int(np.argwhere(big)[0][0])
        raise InvalidArgument(
            field, f"row {i} = {arr[i].tolist()} exceeds |coordinate| <= {MAX_COORDINATE_M:g} m"
        )
    if unique and arr.shape[0] > 1:
        _check_no_duplicates(arr, field)
    arr.setflags(write=False)
    return arr


def _check_no_duplicates(arr: np.ndarray, field: str) -> None:
    # rows as complex numbers x + iy: numpy sorts those by (x, y), and == compares both parts
    key = np.ascontiguousarray(arr, dtype=float).view(np.complex128).ravel()
    order = np.argsort(key, kind="stable")
    s = key[order]
    same = s[1:] == s[:-1]
    if same.any():
        k = int(np.argmax(same))
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise InvalidArgument(field, f"rows {i} and {j} are the same point {arr[i].tolist()} (remove duplicates)")


def check_finite(arr: np.ndarray, field: str) -> None:
    """Raise InvalidArgument naming the first NaN/inf entry of ``arr``."""
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InvalidArgument(field, f"entry {idx} is {arr[idx]!r}; every value must be finite")


def as_vector(value: object, field: str, length: int) -> np.ndarray:
    """Return ``value`` as a read-only finite float vector of the given length."""
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidArgument(field, f"cannot be read as doubles ({exc})") from None
    if arr.shape != (length,):
        raise InvalidArgument(field, f"must have {length} entries, got shape {np.shape(value)}")
    check_finite(arr, field)
    arr.setflags(write=False)
    return arr


def as_scalar(value: object, field: str, *, low: float = -math.inf, high: float = math.inf,
              low_open: bool = False) -> float:
    """Return ``value`` as a finite float in [low, high] (or (low, high] if ``low_open``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidArgument(field, f"must be a number, got {type(value).__name__} {value!r}"[:200])
    try:
        x = float(value)
    except OverflowError:          # a Python int or Fraction beyond the double range
        raise InvalidArgument(field, f"{describe(value)} lies beyond the double range (|x| < 1.8e308)") from None
    if not math.isfinite(x):
        raise InvalidArgument(field, f"must be finite, got {x!r}")
    if x > high or x < low or (low_open and x == low):
        bracket = "(" if low_open else "["
        raise InvalidArgument(field, f"must lie in {bracket}{low:g}, {high:g}], got {x!r}")
    return x


def describe(value: object) -> str:
    """A short description of a huge number (its repr may have hundreds of digits)."""
    try:
        digits = len(str(abs(int(value))))
    except (TypeError, ValueError, OverflowError):
        digits = 0
    return f"a number of {digits} digits" if digits > 20 else repr(value)


def as_coefficients(P: object, q: object, r: object) -> tuple[np.ndarray, np.ndarray, float]:
    """Validate ellipse coefficients: P (2, 2) exactly symmetric, q (2,), r scalar; all finite, bounded."""
    try:
        Pa = np.array(P, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidArgument("P", f"cannot be read as a 2x2 matrix of doubles ({exc})") from None
    if Pa.shape != (2, 2):
        raise InvalidArgument("P", f"must have shape (2, 2), got {Pa.shape}")
    check_finite(Pa, "P")
    if Pa[0, 1] != Pa[1, 0]:
        raise InvalidArgument("P", f"must be symmetric, got P[0,1]={Pa[0, 1]!r} != P[1,0]={Pa[1, 0]!r}")
    qa = as_vector(q, "q", 2)
    ra = as_scalar(r, "r")
    for name, arr in (("P", Pa), ("q", qa), ("r", np.array([ra]))):
        if np.any(np.abs(arr) > MAX_COEFFICIENT):
            raise InvalidArgument(name, f"{arr.tolist()} exceeds |coefficient| <= {MAX_COEFFICIENT:g}")
    Pa.setflags(write=False)
    return Pa, qa, ra


def require_type(value: object, kind: type | tuple[type, ...], field: str) -> None:
    """Raise InvalidArgument unless ``value`` is an instance of ``kind`` (named in the message)."""
    if not isinstance(value, kind):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        raise InvalidArgument(field, f"must be a {names}, got {type(value).__name__} {value!r}"[:300])
