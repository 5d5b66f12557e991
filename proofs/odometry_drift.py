"""Claim: under the stated odometry drift model the evidence margins of rawsafe.core.drift keep every certified swept
body in space the scans showed truly free, and the simulated odometry stays inside the model.

Frames (rawsafe.core.drift): A(t) = X(t) O(t)^-1 takes odometry coordinates to the world; the drift between t1 <= t2
is D = A(t1)^-1 A(t2), a rigid motion y -> R(phi) (y - o2) + o2 + e with |e| <= e_p = a + b s, |phi| <= e_th = c + d s
(s the odometer travel between them).

1. |D(y) - y| = |(R(phi) - I)(y - o2) + e| <= e_th |y - o2| + e_p: |R(phi) v - v|^2 = (2 - 2 cos phi)|v|^2 and
   2 - 2 cos phi <= phi^2 (proofs/error_bounds.py).  So margin(s, l) = a + b s + (c + d s) l bounds the drift of
   every point within l of o2; the code's margin is at least that (compared in rationals).
2. margin is nondecreasing in s and l (its partial derivatives b + d l and c + d s are >= 0), so an age rounded up,
   clamped at 0, or a lever bounded from above only makes it larger.
3. The inverse: D^-1(y) - y = (R(-phi) - I)(y - o2 - e) - e, so |D^-1(y) - y| <= e_p + e_th (|y - o2| + e_p): the
   verifier's contradiction test reaches that far around a return (one more position term in the lever).
4. A cell c whose band-mu evidence holds (c + B(mu) in the scan's free region F, margin(age, l) <= mu): each z in
   c has D(z) in B(z, mu), inside c + B(mu), inside F.  The true point A(t2)(z) = A(t1)(D(z)) is truly free.
5. Continuity: the next odometry pose differs from the dead-reckoned end by the odometry's relative error over the
   motion (<= a + b s, frame-independent in length) plus the true path's deviation from the commanded one
   (<= e_t): the code's jump is at least a + b s + e_t and c + d s.
6. The simulated odometry O = X + (q + r, phi), |phi| <= Phi: the relative translation error in the frame at t1 is
   R(-th1)[(R(-phi1) - I) dX + R(-phi1) dp] (an identity), of length <= Phi |dX| + |dp|; with |dX| <= s,
   |dq| <= (b - Phi) s, |dr| <= a and Phi <= min(b, c) / 2 it is <= a + b s, and the heading error |phi2 - phi1|
   <= 2 Phi <= c.
7. The odometer: travel = translation + rho x rotation (an arc of length L and radius R turns L / R); the code's
   travel is at least that.
"""

from __future__ import annotations

import math

import sympy as sp

from rawsafe.core.bounds import ErrorBounds
from rawsafe.core.drift import OdometryDrift
from rawsafe.core.footprint import Pose
from rawsafe.core.motion import ArcMotion, LineMotion, TurnMotion

from ._core import Claim, require, require_identity, require_nonnegative

#: (a, b, c, d, rho) samples: each term alone, and the typical model
_MODELS = ((0.01, 0.0, 0.0, 0.0, 0.25), (0.0, 0.02, 0.0, 0.0, 0.25), (0.0, 0.0, 0.0087, 0.0, 0.25),
           (0.0, 0.0, 0.0, 0.0175, 0.25), (0.01, 0.02, 0.0087, 0.0175, 0.4))


def _rot(phi):
    return sp.Matrix([[sp.cos(phi), -sp.sin(phi)], [sp.sin(phi), sp.cos(phi)]])


def check(drift: type = OdometryDrift, bounds: type = ErrorBounds) -> None:
    phi, th = sp.symbols("phi theta", real=True)
    yx, yy, ox, oy, ex, ey = sp.symbols("y_x y_y o_x o_y e_x e_y", real=True)
    y, o, e = sp.Matrix([yx, yy]), sp.Matrix([ox, oy]), sp.Matrix([ex, ey])
    D = lambda p: _rot(phi) * (p - o) + o + e      # noqa: E731
    require_identity(sp.simplify((D(y) - y - ((_rot(phi) - sp.eye(2)) * (y - o) + e)).norm()), 0,
                     "D(y) - y = (R(phi) - I)(y - o2) + e")
    inverse = _rot(-phi) * (y - o - e) + o
    require_identity(sp.simplify((D(inverse) - y).norm()), 0, "D^-1(y) = R(-phi)(y - o2 - e) + o2")
    require_identity(sp.simplify((inverse - y - ((_rot(-phi) - sp.eye(2)) * (y - o - e) - e)).norm()), 0,
                     "D^-1(y) - y = (R(-phi) - I)(y - o2 - e) - e")
    a, b, c, d, s, lev = sp.symbols("a b c d s l", nonnegative=True)
    margin = a + b * s + (c + d * s) * lev
    require_nonnegative(sp.diff(margin, s), "d margin / d age = b + d l >= 0")
    require_nonnegative(sp.diff(margin, lev), "d margin / d lever = c + d s >= 0")

    # 6: the simulated odometry's relative translation error, an identity
    th1, p1, p2 = sp.symbols("theta_1 phi_1 phi_2", real=True)
    x1, x2, q1, q2 = (sp.Matrix(sp.symbols(f"{n}_x {n}_y", real=True)) for n in ("X1", "X2", "p1", "p2"))
    odom = _rot(-(th1 + p1)) * ((x2 + q2) - (x1 + q1))
    true = _rot(-th1) * (x2 - x1)
    claimed = _rot(-th1) * ((_rot(-p1) - sp.eye(2)) * (x2 - x1) + _rot(-p1) * (q2 - q1))
    require_identity(sp.simplify((odom - true - claimed).norm()), 0, "the simulated odometry's translation error")

    q = sp.Rational
    for a_, b_, c_, d_, rho in _MODELS:
        m = drift(a_, b_, c_, d_, rho)
        for age, lever in ((0.0, 0.5), (1.0, 2.0), (7.5, 0.3)):
            need = q(a_) + q(b_) * q(age) + (q(c_) + q(d_) * q(age)) * q(lever)
            require(bool(q(float(m.margin(age, lever))) >= need), f"margin covers {m} at age {age}, lever {lever}")
        for motion, translation, rotation in ((LineMotion(Pose(0.0, 0.0, 0.0), 1.5), 1.5, 0.0),
                                             (TurnMotion(Pose(0.0, 0.0, 0.0), 2.0, 1), 0.0, 2.0),
                                             (ArcMotion(Pose(0.0, 0.0, 0.0), 1.2, 1, 1, 0.8), 1.2, 1.5)):
            need = q(translation) + q(rho) * q(rotation)
            require(bool(q(m.travel([motion])) >= need), f"travel covers a {type(motion).__name__} under {m}")
        e_t = 0.02
        eb = bounds(tracking_m=e_t, odometry=m)
        for motion in (LineMotion(Pose(0.0, 0.0, 0.0), 0.7), TurnMotion(Pose(0.0, 0.0, 0.0), 1.0, -1)):
            s_ = q(m.travel([motion]))
            jump_m, jump_rad = eb.jump([motion])
            require(bool(q(jump_m) >= q(a_) + q(b_) * s_ + q(e_t)), f"jump covers a + b s + e_t under {m}")
            require(bool(q(jump_rad) >= q(c_) + q(d_) * s_), f"jump covers c + d s under {m}")
        still = eb.standstill
        require(bool(q(still[0]) >= q(a_) and q(still[1]) >= q(c_)), f"standstill covers a, c under {m}")
    require(math.isinf(float(drift(0.01).margin(math.inf, 1.0))), "evidence never seen counts for nothing")


CLAIM = Claim(
    name="odometry_drift",
    statement="Under odometry drift a + b s, c + d s between any two instants, a cell whose band-mu evidence has "
              "margin(age, lever) <= mu keeps the drifted point in the scan's free region; the simulated odometry "
              "stays inside the model.",
    symbols="|D(y) - y| <= a + b s + (c + d s)|y - o2|; |D^-1(y) - y| <= e_p + e_th(|y - o2| + e_p); "
            "jump >= a + b s + e_t, c + d s; travel >= L + rho |rotation|",
    check=check,
    assumptions=("the odometry's relative pose error between any two instants is within the stated model",
                 "the plant executes each motion from the true pose, within e_t"),
)
