"""The strict JSON schema helpers of the trusted formats (certificates, episode logs): every number is a
JSON number or a decimal string that denotes a double exactly; objects have exactly their fields; a
violation is InvalidArgument naming the field.  numpy and the standard library only."""

from __future__ import annotations

import math
import re
from decimal import Decimal
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from .ellipse import Ellipse
from .footprint import Pose
from .motion import ArcMotion, LineMotion, Motion, TurnMotion
from .strict_json import Number, exact_double


def number(value: Any, field: str) -> float:
    """One recorded number, decided on its exact decimal value: a JSON number as written
    (:class:`~rawsafe.core.strict_json.Number`) or an int, or a decimal string of ASCII digits, that *is* a
    finite double exactly; a Python float (a record built in memory) is one already.  Anything a parser would
    have to round is refused: a rounded parse is never a decision."""
    if isinstance(value, bool) or not isinstance(value, (str, int, float, Number)):
        raise InvalidArgument(field, f"must be a number or a decimal string, got {show(value)}")
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidArgument(field, f"must be finite, got {value!r}")
        return value
    if isinstance(value, int):
        dec = Decimal(value)
    else:
        text = value.text if isinstance(value, Number) else value
        if len(text) > MAX_NUMBER_CHARS:
            raise InvalidArgument(field, f"is a {len(text)}-character number, longer than any double's expansion")
        if not _DECIMAL.fullmatch(text):
            raise InvalidArgument(field, f"is not a decimal number in ASCII digits: {show(value)}")
        try:
            dec = Decimal(text)
        except ArithmeticError:                    # an exponent beyond Decimal's own range
            raise InvalidArgument(field, f"{show(value)} lies far beyond the double range") from None
    x = exact_double(dec)
    if x is None:
        raise InvalidArgument(field, f"{show(value)} is not exactly a double (write its exact decimal expansion)")
    return x


#: the JSON number grammar, ASCII digits only (Decimal() would also take Arabic-Indic and other digits)
_DECIMAL = re.compile(r"-?(?:0|[1-9][0-9]*)(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?")
#: a double's exact expansion has at most 767 significant digits; with a sign, a point and an exponent
#: (or up to 324 leading zeros in plain notation) it stays below this
MAX_NUMBER_CHARS = 1100


def show(value: Any) -> str:
    if isinstance(value, int) and abs(value) > 10**50:
        return f"an integer of {value.bit_length()} bits"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def array(value: Any, field: str, shape: tuple[int | None, ...]) -> np.ndarray:
    def walk(v: Any, path: str, depth: int) -> Any:
        if depth == len(shape):
            return number(v, path)
        if not isinstance(v, list) or (shape[depth] is not None and len(v) != shape[depth]):
            raise InvalidArgument(path, f"must be a list of length {shape[depth] or 'n'}, got {show(v)}")
        return [walk(x, f"{path}[{i}]", depth + 1) for i, x in enumerate(v)]

    arr = np.array(walk(value, field, 0), dtype=float)
    return arr.reshape((0,) + tuple(s or 0 for s in shape[1:])) if arr.size == 0 else arr


def json_object(value: Any, field: str, required: set[str], optional: set[str] = frozenset()) -> dict:
    """``value`` as a JSON object with exactly the ``required`` keys (and some ``optional`` ones)."""
    if not isinstance(value, dict):
        raise InvalidArgument(field, f"must be a JSON object, got {show(value)}")
    missing = sorted(required - set(value))
    if missing:
        raise InvalidArgument(f"{field}.{missing[0]}" if field else missing[0], "is missing")
    unknown = sorted(set(value) - required - optional)
    if unknown:
        where = f"{field}.{unknown[0]}" if field else unknown[0]
        known = ", ".join(sorted(required | optional))
        raise InvalidArgument(where, f"is not a field here (known: {known})")
    return value


def one_of(value: Any, field: str, allowed: tuple) -> Any:
    if isinstance(value, bool) or value not in allowed:
        raise InvalidArgument(field, f"must be one of {list(allowed)}, got {show(value)}")
    return value


def typed(value: Any, field: str, kind: type) -> Any:
    """``value`` if it is a ``kind`` (an int is never a bool)."""
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise InvalidArgument(field, f"must be a {kind.__name__}, got {show(value)}")
    return value


def ellipse_field(value: Any, field: str) -> Ellipse:
    e = json_object(value, field, {"P", "q", "r"})
    P, q, r = array(e["P"], f"{field}.P", (2, 2)), array(e["q"], f"{field}.q", (2,)), number(e["r"], f"{field}.r")
    try:
        return Ellipse(P, q, r)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{field}.{exc.field}", str(exc).split(": ", 1)[-1]) from None


def pose_field(value: Any, field: str) -> Pose:
    x, y, theta = array(value, field, (3,))
    try:
        return Pose(x, y, theta)
    except InvalidArgument as exc:
        raise InvalidArgument(field, str(exc)) from None


def motion_field(value: Any, field: str) -> Motion:
    kind = one_of(value.get("kind") if isinstance(value, dict) else None, f"{field}.kind", ("line", "arc", "turn"))
    if kind == "turn":
        d = json_object(value, field, {"kind", "start", "angle", "turn"})
        pose = pose_field(d["start"], f"{field}.start")
        try:
            return TurnMotion(pose, number(d["angle"], f"{field}.angle"), one_of(d["turn"], f"{field}.turn", (1, -1)))
        except InvalidArgument as exc:
            raise InvalidArgument(f"{field}.{exc.field}", str(exc).split(": ", 1)[-1]) from None
    base = {"kind", "start", "length", "gear"}
    d = json_object(value, field, base | ({"steer", "turning_radius"} if kind == "arc" else set()))
    pose, length = pose_field(d["start"], f"{field}.start"), number(d["length"], f"{field}.length")
    gear = one_of(d["gear"], f"{field}.gear", (1, -1))
    try:
        if kind == "line":
            return LineMotion(pose, length, gear)
        return ArcMotion(pose, length, gear, one_of(d["steer"], f"{field}.steer", (1, -1)),
                         number(d["turning_radius"], f"{field}.turning_radius"))
    except InvalidArgument as exc:
        raise InvalidArgument(f"{field}.{exc.field}", str(exc).split(": ", 1)[-1]) from None
