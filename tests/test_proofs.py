"""pytest collects every claim, and for each a mutation that must make check() fail.

The tests run in a clone, so they import its top-level proofs/ folder (installed as rawsafe.proofs)."""

import functools
import math

import pytest

import proofs
from proofs import (
    ProofFailed,
    arc_cover,
    congruence,
    disc_sweep,
    error_bounds,
    known_free,
    level_gap,
    metric_gap,
    motion_segments,
    occlusion,
    odometry_drift,
    overlap,
    passive_safety,
    positive_radius,
    row_operations,
    swept_region,
    vertex_sufficiency,
)


@pytest.mark.parametrize("claim", proofs.CLAIMS, ids=lambda c: c.name)
def test_claim_holds(claim):
    claim.check()


def _flipped_row_ops():
    import sympy as sp

    from proofs.row_operations import u2, u3, u4, u11, u22

    S = u22 - u2**2 / u11
    w = u4 - u2 * u3 / u11
    r = sp.Symbol("r", real=True)
    lam = r - u3**2 / u11 - w**2 / S
    return [(2, 0, -u3 / u11), (1, 0, u2 / u11), (2, 1, w / S), (0, 1, u2 / S), (1, 2, w / lam),
            (0, 2, (u3 - w * u2 / S) / lam), (0, None, u11), (1, None, S)]


def _half_angle_upper(*args):
    from rawsafe.core.exact import half_angle_upper

    return half_angle_upper(*args)


def _wrong_arc_coefficients(*args):
    from rawsafe.core.exact import arc_coefficients

    A0, A1, B1, A2, B2 = arc_coefficients(*args)
    return A0, A1, -B1, A2, B2


def _unclamped(c, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = ((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / (dx * dx + dy * dy or 1)
    return (a[0] + t * dx - c[0]) ** 2 + (a[1] + t * dy - c[1]) ** 2


class _no_lever_arm:
    def __init__(self, pose_m=0.0, pose_rad=0.0, tracking_m=0.0, decel=0.0):
        self.pose_m, self.tracking_m = pose_m, tracking_m
        self.real = __import__("rawsafe.core.bounds", fromlist=["ErrorBounds"]).ErrorBounds(decel=decel)

    def stopping_motion(self, last, speed):
        return self.real.stopping_motion(last, speed)

    def scan_margin(self, offset, reach):
        return self.pose_m

    def motion_margin(self, circumradius, length):
        return self.pose_m + self.tracking_m


class _half_stop(_no_lever_arm):
    def __init__(self, pose_m=0.0, pose_rad=0.0, tracking_m=0.0, decel=0.0):
        from rawsafe.core.bounds import ErrorBounds

        self.real = ErrorBounds(pose_m=pose_m, pose_rad=pose_rad, tracking_m=tracking_m, decel=decel)
        self.scan_margin, self.motion_margin = self.real.scan_margin, self.real.motion_margin

    def stopping_motion(self, last, speed):
        return self.real.stopping_motion(last, speed / 2 ** 0.5)


def _drift_without(term):
    """OdometryDrift with one term of its margin (or the rotation of its travel) left out."""
    from rawsafe.core.drift import OdometryDrift

    class Mutant(OdometryDrift):
        def margin(self, age, lever):
            a = 0.0 if term == "a" else self.position_m
            b = 0.0 if term == "b" else self.position_per_m
            c = 0.0 if term == "c" else self.heading_rad
            d = 0.0 if term == "d" else self.heading_rad_per_m
            return OdometryDrift(a, b, c, d, self.turn_radius_m).margin(age, lever)

        def travel(self, motions):
            if term != "rotation":
                return super().travel(motions)
            return sum(m.length for m in motions if type(m).__name__ != "TurnMotion")
    return Mutant


class _jump_without_tracking:
    def __init__(self, tracking_m=0.0, odometry=None):
        from rawsafe.core.bounds import ErrorBounds

        self.real = ErrorBounds(odometry=odometry)
        self.jump, self.standstill = self.real.jump, self.real.standstill


def _reach(*args):
    from rawsafe.core.drift import evidence_reach

    return evidence_reach(*args)


def _rest_by(*args):
    from rawsafe.core.moving import rest_by

    return rest_by(*args)


def _no_braking_time(**kw):
    from rawsafe.core.bounds import ErrorBounds

    class NoBraking(ErrorBounds):
        def rest_time(self, speed: float) -> float:
            return 0.0
    return NoBraking(**kw)


def _near_disc_without_margin():
    """A map that stamps the near disc's cells in every band without growing them by the band's margin."""
    import numpy as np

    from rawsafe.core.known_free import KnownFree

    class Careless(KnownFree):
        def _add_near_disc(self, sensor, angles, rho):
            i, j, corners = self._cells_near(sensor, float(np.max(rho)))
            far = np.max(np.hypot(*(corners - sensor).transpose(2, 0, 1)), axis=0)
            for band in range(len(self.stamps.bands)):
                self._mark(i, j, far <= float(np.min(rho)), band)
            return 0
    return Careless


MUTATIONS = {
    **{f"odometry_drift: the margin without its {t} term": (lambda t=t: odometry_drift.check(drift=_drift_without(t)))
       for t in "abcd"},
    "odometry_drift: a turn on the spot counted as no travel": lambda: odometry_drift.check(
        drift=_drift_without("rotation")),
    "odometry_drift: the jump without the tracking bound": lambda: odometry_drift.check(bounds=_jump_without_tracking),
    "passive_safety: the reach without the obstacle speed": lambda: passive_safety.check(
        reach=lambda drift, speed, *a: _reach(drift, 0.0, *a)),
    "passive_safety: at rest without braking": lambda: passive_safety.check(bounds=_no_braking_time),
    "passive_safety: at rest without the latency": lambda: passive_safety.check(
        at_rest=lambda t, period, latency, rest, dt=0.0: _rest_by(t, period, 0.0, rest, dt)),
    "passive_safety: the near disc stamped without the band's margin": lambda: passive_safety.check(
        known_map=_near_disc_without_margin()),
    "row_operations: a sign in the first row operation": lambda: row_operations.check(_flipped_row_ops()),
    "congruence: centre +P^-1 q/2": lambda: congruence.check(centre_sign=1),
    "level_gap: body margin -1 -> -1/2": lambda: level_gap.check(body_level=-0.5),
    "level_gap: obstacle level at the safe level": lambda: level_gap.check(obstacle_level=0.0),
    "positive_radius: S(u11) > 0 dropped": lambda: positive_radius.check(assume_schur_positive=False),
    "metric_gap: speed identity off by one": lambda: metric_gap.check(speed_bound_slack=1, samples=1),
    "vertex_sufficiency: weights not summing to 1": lambda: vertex_sufficiency.check(normalise_weights=False),
    "motion_segments: sign of B1 flipped": lambda: motion_segments.check(coefficients=_wrong_arc_coefficients),
    "occlusion: sensor not inside (f(s) < 0 dropped)": lambda: occlusion.check(sensor_inside=False),
    "arc_cover: U rounded one ulp down": lambda: arc_cover.check(
        half_angle=lambda *a: math.nextafter(_half_angle_upper(*a), -math.inf)),
    "arc_cover: one series term fewer (ends on the wrong sign)": lambda: arc_cover.check(series_terms=10),
    "swept_region: the chord's midpoint instead of the tangents' meeting point": lambda: swept_region.check(
        tangent=lambda c, p, q, cos: ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2)),
    "disc_sweep: the projection not clamped to the segment": lambda: disc_sweep.check(distance=_unclamped),
    "error_bounds: the heading error's lever arm left out": lambda: error_bounds.check(bounds=_no_lever_arm),
    "error_bounds: half the stopping distance": lambda: error_bounds.check(bounds=_half_stop),
    "known_free: half the corner reach": lambda: known_free.check(
        penetration=lambda chord: chord / (4 * math.tan(math.radians(20) / 2))),
}


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_mutated_claim_fails(name):
    with pytest.raises(ProofFailed):
        MUTATIONS[name]()


def test_level_gap_follows_the_code_margins(monkeypatch):
    from rawsafe import core as monitor

    monkeypatch.setattr(monitor, "BODY_LEVEL", -0.5)
    with pytest.raises(ProofFailed):
        level_gap.check()


def test_metric_gap_checks_the_code(monkeypatch):
    from rawsafe import Ellipse

    real = Ellipse.metric_gap
    monkeypatch.setattr(Ellipse, "metric_gap", lambda self, *a: 1.5 * real(self, *a))
    with pytest.raises(ProofFailed):
        metric_gap.check(samples=1)


def test_overlap_fails_without_vertex_sufficiency(monkeypatch):
    monkeypatch.setattr(overlap.vertex_sufficiency, "check",
                        functools.partial(vertex_sufficiency.check, normalise_weights=False))
    with pytest.raises(ProofFailed):
        overlap.check()


def test_runner_reports_failures(monkeypatch):
    bad = proofs.Claim("broken", "a claim that cannot hold", "1 = 2", lambda: level_gap.check(paper_gap=2))
    monkeypatch.setattr(proofs, "CLAIMS", (bad,))
    outcomes = proofs.run_all()
    assert not outcomes[0].ok and outcomes[0].status == "FAILED"
    assert "FAILED" in proofs.format_table(outcomes) and "1 failed" in proofs.format_table(outcomes)
