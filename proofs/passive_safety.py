"""Claim: with everything moving at <= V, a motion whose swept cells all pass the aged-evidence test at the time the
robot is at rest meets no obstacle while it moves (passive safety), and the code's times and reaches bound the
argument's (rawsafe.core.moving).

1. Obstacle reach.  An obstacle point q moves at <= V, so |q(tau) - q(t1)| <= V (tau - t1).  A scan at t1 showed
   c + B(mu) free: dist(q(t1), c) > mu.  Then dist(q(tau), c) > mu - V (tau - t1) for every tau >= t1.
2. With drift.  A motion point z in c (odometry frame of the later pose) is D(z) in the scan's frame, with
   |D(z) - z| <= m (the drift's margin, proofs/odometry_drift.py), so dist(D(z), c) <= m.  If
   m + V (T - t1) <= mu and t1 <= tau <= T, then dist(q(tau), c) > mu - V (tau - t1) >= m >= dist(D(z), c): the
   obstacle is not where the body is, at any time up to T.  The code's reach (evidence_reach) is at least
   m + V (T - t1) (compared in rationals), and nondecreasing in the age (so a later T only asks for more).
3. At rest by T.  Braking at a from v stops after v / a s (v(t) = v - a t); the code's rest time is at least that.
   A command decided at t drives the latency L, then period P, then brakes: at rest by t + L + P + v / a, which
   rest_by bounds.  The verifier dates a step's motions from the next record (they are over by then): at rest by
   t_next + L + rest; with a latency the shield adds one period, so a stop in the next cycle (braking from the end
   of the L it still drives) is covered: (t + P) + P + L + r = t + 2 P + L + r.
4. The full circle's disc.  Its wedges tile the directions, each free up to its radius, so the disc of the smallest
   radius about the sensor is free: every point of a cell the code stamps from that disc (grown by the band's
   margin) lies in the sector of its wedge (checked on a random scan, sampled).
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from rawsafe.core.bounds import ErrorBounds
from rawsafe.core.drift import OdometryDrift, evidence_reach
from rawsafe.core.known_free import KnownFree
from rawsafe.core.moving import rest_by

from ._core import Claim, require, require_identity, require_nonnegative


def check(reach=evidence_reach, bounds: type = ErrorBounds, at_rest=rest_by, known_map: type = KnownFree,
          samples: int = 200) -> None:
    V, t1, tau, T, m = sp.symbols("V t_1 tau T m", nonnegative=True)
    # 1-2: with m + V (T - t1) + s = mu (s >= 0) and T = tau + y (y >= 0), the obstacle's distance bound
    # mu - V (tau - t1) exceeds m by V y + s
    s, y = sp.symbols("s y", nonnegative=True)
    gap = (m + V * (T - t1) + s - V * (tau - t1) - m).subs(T, tau + y)
    require_nonnegative(sp.expand(gap), "mu - V (tau - t1) >= m when m + V (T - t1) <= mu and tau <= T")
    require_nonnegative(sp.diff(m + V * (T - t1), T), "the reach grows with the time at rest")
    q = sp.Rational
    drifts = (None, OdometryDrift(0.01, 0.02, 0.0087, 0.0175))
    for drift in drifts:
        for speed, age_m, age_s, lever in ((1.5, 0.0, 0.6, 0.5), (0.8, 1.2, 2.0, 2.5), (0.0, 0.5, 3.0, 1.0)):
            need = q(speed) * q(age_s) + (0 if drift is None else q(float(drift.margin(age_m, lever))))
            got = float(reach(drift, speed, age_m, age_s, lever))
            require(bool(q(got) >= need), f"reach covers V age + drift (V {speed}, {age_s} s, drift {drift})")
        require(math.isinf(float(reach(drift, 1.0, math.inf, math.inf, 1.0))), "evidence never seen counts for nothing")
    # 3: braking time and the time budget
    v, a, L, P, r, t = sp.symbols("v a L P r t", positive=True)
    require_identity(sp.solve(sp.Eq(v - a * t, 0), t)[0], v / a, "braking at a from v stops after v / a")
    require_identity((t + P) + P + L + r, t + 2 * P + L + r, "the next cycle's stop is covered by one more period")
    for speed, decel in ((0.5, 1.0), (1.3, 0.7), (0.0, 2.0)):
        b = bounds(decel=decel, obstacle_speed=1.0)
        require(bool(q(b.rest_time(speed)) >= q(speed) / q(decel)), f"rest time covers v / a ({speed}, {decel})")
    for args in ((0.0, 0.1, 0.0, 0.5, 0.0), (12.3, 0.05, 0.02, 0.31, 0.05)):
        need = sum(q(x_) for x_ in args)
        require(bool(q(at_rest(*args)) >= need), f"at rest by t + L + P + rest (+ P): {args}")
    # 4: the full circle's near disc, on the code
    rng = np.random.default_rng(4)
    known = known_map((-5, -5, 5, 5), 0.1, bounds=ErrorBounds(decel=1.0, obstacle_speed=1.0))
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    rho = np.where(rng.random(720) < 0.5, rng.uniform(0.6, 3.0, 720), 3.0)
    known.add_scan(np.array([0.03, -0.02]), 0.4, angles, rho, 3.0, full_circle=True)
    for band, mu in enumerate(known.bands):           # near the sensor: where only the disc rule can stamp
        ii, jj = np.meshgrid(np.arange(40, 60), np.arange(40, 60), indexing="ij")
        stamped = known.stamps.readings(band, ii.ravel(), jj.ravel()) > -np.inf
        cells = np.stack([ii.ravel()[stamped], jj.ravel()[stamped]], 1)
        for c in cells[rng.permutation(len(cells))[:max(1, samples // len(known.bands))]]:
            corner = known.origin + known.cell * c.astype(float)
            for u, w in rng.random((4, 2)):
                p = corner + known.cell * np.array([u, w]) + mu * _unit(rng)
                require(_in_sectors(p - [0.03, -0.02], 0.4, angles, rho, known),
                        f"a cell stamped in band {band} lies, grown by {mu:.3g} m, in the sectors")


def _unit(rng) -> np.ndarray:
    a = rng.uniform(0, 2 * math.pi)
    return rng.uniform(0, 1) * np.array([math.cos(a), math.sin(a)])


def _in_sectors(rel: np.ndarray, heading: float, angles: np.ndarray, rho: np.ndarray, known: KnownFree) -> bool:
    """The point (relative to the sensor) lies in the free sector of the wedge its bearing falls in."""
    bearing = (math.atan2(rel[1], rel[0]) - heading - angles[0]) % (2 * math.pi) + angles[0]
    k = int(np.searchsorted(angles, bearing, side="right") - 1) % len(angles)
    dphi = (angles[(k + 1) % len(angles)] - angles[k]) % (2 * math.pi)
    d = min(rho[k], rho[(k + 1) % len(angles)])
    depth = known.assumption.penetration(2 * d * math.sin(dphi / 2))
    return bool(float(np.hypot(*rel)) <= (d - depth / math.cos(dphi / 2)) * math.cos(dphi / 2))


CLAIM = Claim(
    name="passive_safety",
    statement="With every obstacle point moving at <= V, a cell whose evidence has drift + V (T - t) <= mu is free "
              "of obstacles at every time up to T; the robot is at rest by the time the code checks, so nothing "
              "moving that fast meets it while it moves.",
    symbols="dist(q(tau), c) > mu - V (tau - t1) >= m >= dist(D(z), c); rest = v / a; "
            "T = t + L + P + v / a (+ P with a latency)",
    check=check,
    assumptions=("every obstacle point moves at <= V (m/s)", "each scan is taken at its step's time",
                 "the robot brakes at >= decel from the recorded speed"),
)
