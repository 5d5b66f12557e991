"""Claim: the margins of rawsafe.core.bounds cover every robot within the stated pose, range and tracking bounds.

The rigid motion T(y) = R(d)(y - p) + p' (|p' - p| <= e_p, |d| <= e_th) takes the recorded pose to the true one.

1. |R(d) v - v|^2 = (2 - 2 cos d) |v|^2 and 2 - 2 cos d <= d^2 (h(d) = d^2 - 2 + 2 cos d has h(0) = h'(0) = 0
   and h'' = 2 - 2 cos d >= 0, and h is even), so |T(y) - y| <= e_p + e_th |y - p|.
2. A scan's free sector S lies within |offset| + max_range of p; T^-1 moves a point x of S by at most
   e_p + e_th (|x - p'|) <= e_p + e_th (|offset| + max_range + e_p) = scan_margin: if B(x, scan_margin) lies
   in S then T^-1(x) does, so x lies in T(S), the truly free region.  Ranges shortened by the range bound
   delta stay at most the true distance to the first obstacle.
4. Braking at a constant deceleration a from v covers v t - a t^2 / 2, largest at t = v / a: v^2 / (2 a);
   a robot that brakes harder stops sooner on the same path.  ``stopping_motion`` continues the last
   motion by at least that (compared on samples).
3. The swept body lies within circumradius + L of p (L the motion's translational length), so T moves it
   at most e_p + e_th (circumradius + L) and tracking adds e_t: motion_margin.  The code's margins are
   compared with these on sample bounds (they may only be larger).
"""

from __future__ import annotations

import sympy as sp

from rawsafe.core.bounds import ErrorBounds
from rawsafe.core.footprint import Pose
from rawsafe.core.motion import LineMotion

from ._core import Claim, require, require_identity, require_nonnegative

_LINE = LineMotion(Pose(0.0, 0.0, 0.0), 1.0)


def check(bounds: type = ErrorBounds) -> None:
    d = sp.Symbol("d", real=True)
    vx, vy = sp.symbols("v_x v_y", real=True)
    R = sp.Matrix([[sp.cos(d), -sp.sin(d)], [sp.sin(d), sp.cos(d)]])
    v = sp.Matrix([vx, vy])
    w = R * v - v
    require_identity(sp.simplify(w.dot(w)), (2 - 2 * sp.cos(d)) * (vx**2 + vy**2), "|R(d) v - v|^2")
    h = d**2 - 2 + 2 * sp.cos(d)
    require_identity(h.subs(d, 0), 0, "h(0) = 0")
    require_identity(sp.diff(h, d).subs(d, 0), 0, "h'(0) = 0")
    require_identity(sp.diff(h, d, 2) / 2, 2 * sp.sin(d / 2) ** 2, "h'' / 2 = 1 - cos d = 2 sin^2(d / 2)")
    require_nonnegative(2 * sp.sin(d / 2) ** 2, "... >= 0")
    require_identity(h.subs(d, -d), h, "h is even")
    t, v, a = sp.symbols("t v a", positive=True)
    travelled = v * t - a * t**2 / 2
    t_stop = sp.solve(sp.diff(travelled, t), t)[0]
    require_identity(travelled.subs(t, t_stop), v**2 / (2 * a), "the stopping distance v^2 / 2a")
    for speed, decel in ((1.0, 0.5), (0.26, 2.5), (3.0, 10.0)):
        stop = bounds(decel=decel).stopping_motion(_LINE, speed)
        need = sp.Rational(speed) ** 2 / (2 * sp.Rational(decel))
        require(stop is not None and bool(sp.Rational(stop.length) >= need),
                f"stopping_motion covers v^2 / 2a at v = {speed}, a = {decel}")
    for e_p, e_th, e_t, offset, reach, circ, length in ((0.05, 0.0175, 0.02, 0.1, 5.0, 0.36, 1.0),
                                                        (0.0, 0.1, 0.0, 0.0, 30.0, 1.0, 0.0),
                                                        (0.3, 0.0, 0.5, 0.7, 2.0, 0.2, 4.0)):
        b = bounds(pose_m=e_p, pose_rad=e_th, tracking_m=e_t)
        q = sp.Rational
        need_scan = q(e_p) + q(e_th) * (q(offset) + q(reach) + q(e_p))
        need_motion = q(e_p) + q(e_th) * (q(circ) + q(length)) + q(e_t)
        require(bool(q(b.scan_margin(offset, reach)) >= need_scan), f"scan_margin covers {b}")
        require(bool(q(b.motion_margin(circ, length)) >= need_motion), f"motion_margin covers {b}")


CLAIM = Claim(
    name="error_bounds",
    statement="Within the stated pose bounds a point moves at most e_p + e_th |y - p|, so the scan and motion "
              "margins keep every certified cell and swept body truly free.",
    symbols="|R(d) v - v| <= |d| |v|; scan_margin >= e_p + e_th (|o| + d + e_p); "
            "motion_margin >= e_p + e_th (rho + L) + e_t; stopping >= v^2 / 2a",
    check=check,
    assumptions=("the true pose is within the bounds at each step", "the plant executes the motion from the true "
                 "pose, within e_t"),
)
