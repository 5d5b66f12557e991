"""The ellipse Psi = {x : f(x) = x^T P x + q^T x + r <= 0} of the paper (§IV-B) and its level sets."""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import InvalidArgument
from ..tolerances import MAX_COEFFICIENT
from . import exact
from .validate import as_coefficients, as_scalar, as_vector

#: from_axes scales P up by this factor until P >= I holds exactly despite the rotation's rounding
FROM_AXES_NUDGE = 1e-12
#: ... at most this many times: a rotation's rounding is undone in one or two (the loop always ends)
FROM_AXES_MAX_NUDGES = 64


def _at_least_identity(P: np.ndarray) -> bool:
    """P - I >= 0, decided as the monitor's ``ellipse_well_formed`` decides it."""
    p11, p12, p22 = (float(v) for v in (P[0, 0], P[0, 1], P[1, 1]))
    return p11 - 1.0 >= 0 and p22 - 1.0 >= 0 and exact.det2_sign(p11, p12, p22, 1.0)[0] >= 0


@dataclass(frozen=True)
class Ellipse:
    """Quadric f(x) = x^T P x + q^T x + r with P symmetric positive definite.

    Units: x in metres; f is dimensionless (P in 1/m^2, q in 1/m).  The level set
    {f <= a} is the ellipse (x - c)^T P (x - c) <= a - Lambda, where
    c = -P^{-1} q / 2 is the centre and Lambda = f(c) the Schur complement
    r - q^T P^{-1} q / 4 (proofs/congruence.py).  In whitened coordinates
    y = P^{1/2}(x - c) it is a disc of radius R(a) = sqrt(a - Lambda); the paper's
    R1 = R(0) and R2 = R(-1).

    Raises
    ------
    InvalidArgument
        If P is not 2x2, not exactly symmetric or not positive definite (decided
        exactly), or any coefficient is NaN/inf or out of range.

    Examples
    --------
    >>> e = Ellipse(P=[[1.0, 0.0], [0.0, 1.0]], q=[0.0, 0.0], r=-4.0)
    >>> e.R1, e.R2, e.metric_gap()
    (2.0, 1.7320508075688772, 0.2679491924311227)
    """

    P: np.ndarray
    q: np.ndarray
    r: float

    def __post_init__(self) -> None:
        P, q, r = as_coefficients(self.P, self.q, self.r)
        p11, p12, p22 = (float(v) for v in (P[0, 0], P[0, 1], P[1, 1]))
        if not (p11 > 0 and exact.det2_sign(p11, p12, p22)[0] > 0):
            raise InvalidArgument("P", f"must be positive definite, got {P.tolist()}")
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "r", r)

    @classmethod
    def from_axes(cls, centre: object, semi_axes: object, angle: float = 0.0, *,
                  depth: float | None = None) -> Ellipse:
        """The ellipse {f <= 0} with ``centre`` (m), ``semi_axes`` (a, b) (m) and the first axis at ``angle``
        (rad, from +x): f(x) = (x - c)^T P (x - c) - depth with P = depth U diag(1 / a^2, 1 / b^2) U^T.

        ``depth`` = -f(c) fixes the scale of f, which the paper's margins are measured in (body at
        f <= -1, obstacles at f >= 1; the level set f = -1 has semi-axes a sqrt(1 - 1 / depth), ...).
        The monitor needs P >= I (``ellipse_well_formed``), i.e. depth >= max(a, b)^2; the default is that
        smallest depth (P's smaller eigenvalue 1: the widest level-set gap).

        Raises
        ------
        InvalidArgument
            A semi-axis not positive and finite, or ``depth`` below max(a, b)^2 (the message gives the
            depth that makes P >= I hold).

        Examples
        --------
        >>> e = Ellipse.from_axes([1.0, 0.0], [3.0, 2.0])
        >>> e.semi_axes().round(6).tolist(), e.eigenvalues.round(6).tolist()
        ([3.0, 2.0], [1.0, 2.25])
        """
        c, ab = as_vector(centre, "centre", 2), as_vector(semi_axes, "semi_axes", 2)
        if not (ab > 0).all():
            raise InvalidArgument("semi_axes", f"must be 2 positive numbers (m), got {ab.tolist()}")
        if not float(ab.max()) <= math.sqrt(MAX_COEFFICIENT):         # depth >= max(a, b)^2 must stay a coefficient
            raise InvalidArgument("semi_axes", f"must be at most sqrt({MAX_COEFFICIENT:g}) = "
                                               f"{math.sqrt(MAX_COEFFICIENT):g} m (the depth, at least their square, "
                                               f"is a coefficient of f), got {ab.tolist()}")
        angle = as_scalar(angle, "angle", low=-1e3, high=1e3)
        smallest = float(ab.max()) ** 2
        d = smallest if depth is None else as_scalar(depth, "depth", high=MAX_COEFFICIENT)
        if not d >= smallest:
            raise InvalidArgument("depth", f"P >= I needs depth = -f(centre) >= max(semi_axes)^2 = {smallest:.6g}; "
                                           f"got {depth!r} (scale it up to {smallest:.6g} or more)")
        with np.errstate(all="ignore"):
            eig = d / ab ** 2
        if not (np.isfinite(eig).all() and eig.max() * (1 + 1e-9) <= MAX_COEFFICIENT):
            raise InvalidArgument("semi_axes", f"{ab.tolist()} with depth {d:.6g} give P's eigenvalues "
                                               f"{eig.tolist()}, beyond |coefficient| <= {MAX_COEFFICIENT:g}")
        u = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        P = u @ np.diag(eig) @ u.T
        P = 0.5 * (P + P.T)
        for _ in range(FROM_AXES_MAX_NUDGES):   # rounding of the rotation (an eigenvalue exactly 1 at the default)
            if _at_least_identity(P):
                break
            P = P * (1.0 + FROM_AXES_NUDGE)
        else:
            raise InvalidArgument("semi_axes", f"{ab.tolist()} at angle {angle!r}: P >= I does not hold after "
                                               f"{FROM_AXES_MAX_NUDGES} nudges of the rounded rotation")
        with np.errstate(all="ignore"):       # an overflow is refused by the constructor, naming q or r
            q, r = -2.0 * P @ c, float(c @ P @ c - d)
        return cls(P, q, r)

    # ---------------------------------------------------------------- evaluation
    def __call__(self, points: np.ndarray) -> np.ndarray:
        """f at one point (2,) or at many (n, 2); returns a float or an (n,) array."""
        pts = np.asarray(points, dtype=float)
        flat = pts.reshape(-1, 2)
        v = exact.quadric_value(self.P[0, 0], self.P[0, 1], self.P[1, 1], self.q[0], self.q[1], self.r,
                                 flat[:, 0], flat[:, 1])
        return float(v[0]) if pts.ndim == 1 else v

    @property
    def coefficients(self) -> tuple[float, float, float, float, float, float]:
        """(p11, p12, p22, q1, q2, r) as floats."""
        P, q = self.P, self.q
        return float(P[0, 0]), float(P[0, 1]), float(P[1, 1]), float(q[0]), float(q[1]), float(self.r)

    def exact_coefficients(self) -> tuple[Fraction, ...]:
        """(p11, p12, p22, q1, q2, r) as exact Fractions of the stored doubles."""
        return tuple(Fraction(v) for v in self.coefficients)

    # ---------------------------------------------------------------- geometry
    @property
    def centre(self) -> np.ndarray:
        """c = -P^{-1} q / 2, in metres (floats; inf where P^{-1} q overflows)."""
        with np.errstate(all="ignore"):
            return -np.linalg.solve(self.P, self.q) / 2.0

    @property
    def schur(self) -> float:
        """Lambda = f(c) = r - q^T P^{-1} q / 4 (the paper's Lambda = -R1^2), in floats; from the exact value
        (to the nearest double, -inf beyond the range) when det P underflows."""
        p11, p12, p22, q1, q2, r = self.coefficients
        det = p11 * p22 - p12 * p12
        if det > 2.0**-900:
            return float(exact.schur_offset(p11, p12, p22, q1, q2, r))
        try:
            return float(self.exact_schur())
        except OverflowError:
            return -math.inf

    def exact_schur(self) -> Fraction:
        """Lambda as an exact rational."""
        return exact.schur_offset(*self.exact_coefficients())

    def whitened_radius(self, level: float = 0.0) -> float:
        """R(level) = sqrt(level - Lambda); NaN when the level set is empty."""
        s = level - self.schur
        return math.sqrt(s) if s >= 0 else math.nan

    @property
    def R1(self) -> float:
        """Whitened radius of the 0 level set (paper Lemma 2, R1^2 = -Lambda)."""
        return self.whitened_radius(0.0)

    @property
    def R2(self) -> float:
        """Whitened radius of the -1 level set (paper eq. (eqR2), R2^2 = -Lambda - 1)."""
        return self.whitened_radius(-1.0)

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of P, ascending, in 1/m^2."""
        return np.linalg.eigvalsh(self.P)

    def semi_axes(self, level: float = 0.0) -> np.ndarray:
        """Semi-axis lengths in metres of {f <= level}, matching ``axes_directions`` (major first)."""
        lam = self.eigenvalues
        return self.whitened_radius(level) / np.sqrt(lam)

    @property
    def axes_directions(self) -> np.ndarray:
        """Unit axis directions as columns; column 0 is the major axis (smallest eigenvalue)."""
        return np.linalg.eigh(self.P)[1]

    def metric_gap(self, low: float = -1.0, high: float = 0.0) -> float:
        """Smallest Euclidean distance in metres between the boundaries of {f <= low} and {f <= high}.

        The level sets are concentric and homothetic, so the distance is
        (R(high) - R(low)) / sqrt(lambda_max(P)), attained along the minor axis:
        for x on the inner boundary and ``|w| = delta``, ``||x + w - c||_P <= R(low) +
        delta sqrt(lambda_max)`` (proofs/metric_gap.py).  For the paper's levels
        (-1, 0) it equals 1 / ((R1 + R2) sqrt(lambda_max(P))).
        """
        if not low < high:
            raise InvalidArgument("low", f"must be < high, got low={low!r}, high={high!r}")
        lam_max = float(self.eigenvalues[-1])
        r_hi, r_lo = self.whitened_radius(high), self.whitened_radius(low)
        if math.isnan(r_hi):
            return math.nan
        if math.isnan(r_lo):
            r_lo = 0.0
        # (R_hi - R_lo) = (high - low) / (R_hi + R_lo) avoids cancellation; numpy floats give inf/0, not errors
        with np.errstate(all="ignore"):
            return float(np.float64(high - low) / ((np.float64(r_hi) + r_lo) * np.sqrt(np.float64(lam_max))))

    def transformed(self, x: float, y: float, theta: float) -> Ellipse:
        """This ellipse, given in a frame at pose (x, y, theta), expressed in the parent frame.

        f'(w) = f(R^T (w - p)): P' = R P R^T, q' = R q - 2 P' p, r' = r - (R q) . p + p^T P' p.
        Computed in floats (P' made exactly symmetric); callers re-check the result.
        """
        c, s = math.cos(theta), math.sin(theta)
        R = np.array([[c, -s], [s, c]])
        p = np.array([x, y])
        P = R @ self.P @ R.T
        P[1, 0] = P[0, 1]
        Rq = R @ self.q
        return Ellipse(P, Rq - 2 * P @ p, float(self.r - Rq @ p + p @ P @ p))

    def boundary(self, level: float = 0.0, n: int = 200) -> np.ndarray:
        """n points on the boundary of {f <= level}, for plotting; shape (n, 2)."""
        R = self.whitened_radius(level)
        if math.isnan(R):
            return np.zeros((0, 2))
        lam, vec = np.linalg.eigh(self.P)
        t = np.linspace(0.0, 2 * math.pi, n)
        circle = np.stack([np.cos(t), np.sin(t)], axis=1) * R / np.sqrt(lam)
        return self.centre + circle @ vec.T

    def to_dict(self) -> dict:
        return {"P": self.P.tolist(), "q": self.q.tolist(), "r": self.r}
