import math
from fractions import Fraction

import numpy as np
import pytest

from rawsafe import (
    ArcMotion,
    Ellipse,
    Footprint,
    InvalidArgument,
    LineMotion,
    Pose,
    check_motion,
    check_step,
    check_transition,
    safe_duration,
)
from rawsafe.core.motion_check import motion_geometry

STEP_CHECKS = ["ellipse_well_formed", "footprint_in_level_-1", "footprint_in_level_0", "obstacles_outside",
               "level_set_gap"]


def test_step_safe_with_margins(disc9, unit_square):
    v = check_step(disc9, unit_square, Pose(0, 0, 0), [[3.5, 0.0], [0.0, -4.0]])
    assert v.safe
    assert [c.name for c in v.checks] == STEP_CHECKS
    assert v.check("footprint_in_level_-1").margin == pytest.approx(-1 - (0.5 - 9))
    assert v.check("obstacles_outside").margin == pytest.approx(3.5**2 - 9 - 1)
    assert v.check("level_set_gap").margin == pytest.approx(3 - math.sqrt(8))
    assert v.check("ellipse_well_formed").margin == pytest.approx(0.0)


def test_step_flags_obstacle_inside(disc9, unit_square):
    v = check_step(disc9, unit_square, Pose(0, 0, 0), [[3.5, 0.0], [2.0, 0.0]])
    assert not v.safe
    bad = v.check("obstacles_outside")
    assert not bad.passed and bad.margin == pytest.approx(4 - 9 - 1)
    assert "point 1" in bad.detail


def test_obstacle_exactly_on_level_one_passes(unit_square):
    e = Ellipse(np.eye(2), [0.0, 0.0], -9.0)
    below = np.nextafter(3.0, 0.0)  # f(below, 1) = below^2 - 8 < 1, by about 9e-16
    assert not check_step(e, unit_square, Pose(0, 0, 0), [[below, 1.0]]).check("obstacles_outside").passed
    assert check_step(e, unit_square, Pose(0, 0, 0), [[0.0, -4.0], [3.0, 1.0]]).safe  # 9 + 1 = 10 exactly


def test_body_outside_minus_one_level(unit_square):
    e = Ellipse(np.eye(2), [0.0, 0.0], -1.2)  # corners at f = 0.5 - 1.2 = -0.7 > -1
    v = check_step(e, unit_square, Pose(0, 0, 0), np.zeros((0, 2)))
    assert not v.check("footprint_in_level_-1").passed
    assert v.check("footprint_in_level_0").passed
    assert not v.safe


def test_p_geq_identity_is_required(unit_square):
    e = Ellipse([[0.5, 0.0], [0.0, 2.0]], [0.0, 0.0], -9.0)
    v = check_step(e, unit_square, Pose(0, 0, 0), [])
    assert not v.check("ellipse_well_formed").passed
    assert v.check("ellipse_well_formed").margin == pytest.approx(-0.5)


def test_empty_cloud_is_valid(disc9, unit_square):
    v = check_step(disc9, unit_square, Pose(0, 0, 0), [])
    assert v.safe and v.check("obstacles_outside").margin == math.inf


def test_other_convex_footprints(disc9):
    pent = Footprint([[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 5, endpoint=False)])
    assert check_step(disc9, pent, Pose(0.5, 0.5, 0.3), [[2.9, 0.0]]).check("footprint_in_level_-1").passed
    assert not check_step(disc9, pent, Pose(2.2, 0.0, 0.0), []).check("footprint_in_level_0").passed


def test_transition_needs_both_ellipses(disc9, unit_square):
    shifted = Ellipse(np.eye(2), [-4.0, 0.0], -5.0)  # disc radius 3 about (2, 0)
    assert check_transition(disc9, shifted, unit_square, Pose(1.0, 0.0, 0.0)).safe
    v = check_transition(disc9, shifted, unit_square, Pose(-1.8, 0.0, 0.0))
    assert v.check("next_footprint_in_current").passed and not v.check("next_footprint_in_next").passed


def dense_max(e, fp, m, n=4000):
    return max(float(e(fp.at(m.pose_at(s))).max()) for s in np.linspace(0, m.length, n))


MOTIONS = [
    LineMotion(Pose(0, 0, 0), 1.0), LineMotion(Pose(0, 0, 0), 2.5), LineMotion(Pose(0, 0, 0.7), 1.9, -1),
    ArcMotion(Pose(0, 0, 0), 1.0), ArcMotion(Pose(0, 0, 0.3), 5.0, -1, -1), ArcMotion(Pose(0, 0, 0), 3.0, 1, 1),
    ArcMotion(Pose(0.3, -0.2, 2.0), 2.0, 1, -1, 2.5), ArcMotion(Pose(0, 0, 0), 6.0, 1, 1, 1.0),
]


@pytest.mark.parametrize("motion", MOTIONS)
def test_motion_verdict_agrees_with_dense_sampling(tilted, unit_square, motion):
    v = check_motion(tilted, unit_square, [motion])
    mx = dense_max(tilted, unit_square, motion)
    if v.safe:
        assert mx <= 0
    else:
        assert mx > -1e-6


def test_motion_line_maximum_at_endpoint_interior_dip_is_fine(unit_square, disc9):
    # Drive through the centre: f dips inside and rises again; the ends decide.
    m = LineMotion(Pose(-1.5, 0.0, 0.0), 3.0)
    assert check_motion(disc9, unit_square, [m]).safe


def test_arc_leaving_and_returning_is_unsafe(unit_square):
    # A disc of radius 2.2 about the origin; circle the origin's neighbour: the far side leaves it.
    e = Ellipse(np.eye(2), [0.0, 0.0], -2.2**2)
    m = ArcMotion(Pose(0.0, 0.0, 0.0), 2 * math.pi, 1, 1, 1.0)  # a full turn about (0, 1)
    assert dense_max(e, unit_square, m) > 0
    assert e(unit_square.at(m.end)).max() < 0  # ends where it started
    assert not check_motion(e, unit_square, [m]).safe


@pytest.mark.parametrize("motion", [m for m in MOTIONS])
def test_safe_duration_is_certified_and_tight(tilted, unit_square, motion):
    T, v = safe_duration(tilted, unit_square, [motion], t_max=10.0)
    assert v.safe
    assert 0 <= T <= motion.duration
    prefix = motion.truncated(T)
    assert dense_max(tilted, unit_square, prefix) <= 0
    if T < motion.duration - 1e-9:  # it stopped early: just beyond T the body leaves f <= 0
        beyond = motion.truncated(min(motion.length, T + 1e-4))
        assert dense_max(tilted, unit_square, beyond, n=200) > 0


@pytest.mark.parametrize("motion", [m for m in MOTIONS])
def test_safe_duration_verdict_is_check_motion_on_what_it_kept(tilted, unit_square, motion):
    """safe_duration reuses its own exact decisions: its verdict equals a fresh check_motion."""
    for path in ([motion], [motion, LineMotion(motion.end, 0.0)], [LineMotion(motion.start, 0.0), motion]):
        T, v = safe_duration(tilted, unit_square, path, t_max=10.0)
        fresh = check_motion(tilted, unit_square, v.inputs["motions"])
        assert v.checks == fresh.checks and v.safe == fresh.safe


def test_safe_duration_over_a_path_and_t_max(disc9, unit_square):
    path = [LineMotion(Pose(0, 0, 0), 0.5), ArcMotion(Pose(0.5, 0, 0), 3.0, 1, 1)]
    T, v = safe_duration(disc9, unit_square, path, t_max=1.0)
    assert T == pytest.approx(1.0) and v.safe and v.check("motion_continuous").passed


def test_discontinuous_path_is_flagged(disc9, unit_square):
    path = [LineMotion(Pose(0, 0, 0), 0.5), LineMotion(Pose(0.7, 0, 0), 0.5)]
    assert not check_motion(disc9, unit_square, path).check("motion_continuous").passed


def test_arc_geometry_covers_the_driven_angle(unit_square):
    m = ArcMotion(Pose(0, 0, 0), 4.0, 1, 1, 1.0)
    g = motion_geometry(unit_square, m)
    assert g.pieces == 3
    assert 2 * g.pieces * math.atan(g.half_tan) >= m.angle


def test_bad_motion_input():
    with pytest.raises(InvalidArgument, match="gear"):
        LineMotion(Pose(0, 0, 0), 1.0, 0)
    with pytest.raises(InvalidArgument, match="length"):
        ArcMotion(Pose(0, 0, 0), -1.0)
    with pytest.raises(InvalidArgument, match="turning_radius"):
        ArcMotion(Pose(0, 0, 0), 1.0, 1, 1, 0.0)
    with pytest.raises(InvalidArgument, match="motions"):
        check_motion(Ellipse(np.eye(2), [0, 0], -9), Footprint.square(), [])


def _rational_line_decision(e, g):
    """The line decision in rationals only (what the filtered one must equal)."""
    from fractions import Fraction

    from rawsafe.core import exact

    F = e.exact_coefficients()
    P, q, r = ((F[0], F[1]), (None, F[2])), (F[3], F[4]), F[5]
    d, L = exact.to_fractions(g.direction), Fraction(g.length)
    for k, w in enumerate(g.vertices):
        a, b, c = exact.line_coefficients(P, q, r, exact.to_fractions(w), d)
        if c > 0 or a * L * L + b * L + c > 0:
            return False, k
    return True, None


def test_filtered_line_decision_equals_the_rational_one(unit_square):
    """Random lines, lines cut at the certified boundary, and lines whose end vertex lies exactly on f = 0."""
    import math

    from rawsafe.core.motion_check import _line_decision

    rng = np.random.default_rng(8)
    cases = []
    for _ in range(200):
        A = rng.normal(size=(2, 2))
        e = Ellipse(A @ A.T + np.eye(2), rng.normal(size=2), float(-rng.uniform(2, 30)))
        m = LineMotion(Pose(*rng.normal(size=2) * 0.3, float(rng.uniform(-math.pi, math.pi))), float(rng.uniform(0, 4)))
        cases.append((e, m))
        T, _ = safe_duration(e, unit_square, [m], t_max=10.0)
        cases += [(e, m.truncated(T)), (e, m.truncated(math.nextafter(T, 10.0)))]
    touching = Ellipse(np.eye(2), [0.0, 0.0], -1.25)          # (0.5, +-0.5) -> (1, +-0.5): f = 0 exactly
    beyond = Ellipse(np.eye(2), [0.0, 0.0], math.nextafter(-1.25, 0.0))
    cases += [(touching, LineMotion(Pose(0, 0, 0), 0.5)), (beyond, LineMotion(Pose(0, 0, 0), 0.5))]
    for e, m in cases:
        g = motion_geometry(unit_square, m)
        decision, k = _line_decision(e, g)
        assert (decision == "safe", k) == _rational_line_decision(e, g)
    assert _line_decision(touching, motion_geometry(unit_square, LineMotion(Pose(0, 0, 0), 0.5)))[0] == "safe"
    assert _line_decision(beyond, motion_geometry(unit_square, LineMotion(Pose(0, 0, 0), 0.5)))[0] == "unsafe"


def _rational_arc_decision(e, g):
    """The arc decision in rationals only (what the filtered one must equal)."""
    from fractions import Fraction

    from rawsafe.core import exact

    F = e.exact_coefficients()
    P, q, r = ((F[0], F[1]), (None, F[2])), (F[3], F[4]), F[5]
    ctr, U = exact.to_fractions(g.centre), Fraction(g.half_tan)
    cs, sn = (1 - U * U) / (1 + U * U), 2 * U / (1 + U * U)
    for k, w in enumerate(g.vertices):
        dx, dy = Fraction(float(w[0])) - ctr[0], Fraction(float(w[1])) - ctr[1]
        for _ in range(g.pieces):
            if not exact.polynomial_nonpositive(
                    exact.arc_quartic(exact.arc_quadratic_form(P, q, r, ctr, (dx, dy), g.sense)), U):
                return "unsafe", k
            dx, dy = cs * dx - g.sense * sn * dy, g.sense * sn * dx + cs * dy
    return "safe", None


def test_filtered_arc_decision_equals_the_rational_one(unit_square):
    """Random arcs (one and several pieces), arcs cut at the certified boundary and one ulp beyond, and
    arcs along which two vertices stay exactly on f = 0 (the quartic is 0: only rationals decide)."""
    import math

    from rawsafe.core import exact
    from rawsafe.core.motion_check import _arc_certainly_safe, _arc_decision

    rng = np.random.default_rng(9)
    cases = []
    for _ in range(150):
        A = rng.normal(size=(2, 2))
        e = Ellipse(A @ A.T + np.eye(2), rng.normal(size=2), float(-rng.uniform(2, 30)))
        m = ArcMotion(Pose(*rng.normal(size=2) * 0.3, float(rng.uniform(-math.pi, math.pi))),
                      float(rng.uniform(0, 5)), int(rng.choice([-1, 1])), int(rng.choice([-1, 1])),
                      float(rng.uniform(0.5, 3)))
        cases.append((e, m))
        T, _ = safe_duration(e, unit_square, [m], t_max=10.0)
        cases += [(e, m.truncated(T)), (e, m.truncated(math.nextafter(T, 10.0)))]
    # rotation about (0, 1) keeps (+-0.5, -0.5) on the circle |x - (0, 1)|^2 = 2.5, i.e. f = 0 throughout
    on = Ellipse(np.eye(2), [0.0, -2.0], -1.5)
    off = Ellipse(np.eye(2), [0.0, -2.0], math.nextafter(-1.5, 0.0))
    arc = ArcMotion(Pose(0.0, 0.0, 0.0), 1.0, 1, 1, 1.0)
    cases += [(on, arc), (off, arc)]
    decided = 0
    for e, m in cases:
        g = motion_geometry(unit_square, m)
        assert _arc_decision(e, g) == _rational_arc_decision(e, g)
        decided += int(_arc_certainly_safe(e, g).all())
    assert decided > 100                                  # the filter does decide most safe arcs
    g = motion_geometry(unit_square, arc)
    touching = np.isclose(((g.vertices - [0.0, 1.0]) ** 2).sum(axis=1), 2.5)
    assert touching.sum() == 2 and _arc_decision(on, g)[0] == "safe"
    assert not _arc_certainly_safe(on, g)[touching].any() and _arc_certainly_safe(on, g)[~touching].all()
    assert _arc_decision(off, g)[0] != "safe"
    # 12 x Bernstein coefficients = 12 x those of the exact subdivision's first step
    k = (Fraction(3), Fraction(-1), Fraction(2, 3), Fraction(5), Fraction(-7))
    U = Fraction(3, 7)
    n = 4
    first = [sum((Fraction(math.comb(j, i), math.comb(n, i)) * k[i] * U**i for i in range(j + 1)), Fraction(0))
             for j in range(n + 1)]
    assert list(exact.bernstein12(k, U)) == [12 * b for b in first]


def test_the_bisection_evaluates_the_body_where_the_truncated_motion_ends_bit_for_bit():
    """safe_duration's float bisection computes the end vertices without building motions: the same floats as
    before (an arc: fp.at(m.truncated(s).end); a line: the start vertices moved by the truncated length), and
    f there in Python floats, e(end vertices).max() to the last bit (also with coefficients at the edge of the
    input domain), so the proposal, and every Delta-T, is unchanged by those shortcuts."""
    import numpy as np

    from rawsafe.core.motion_check import _end_value, _end_vertices

    rng = np.random.default_rng(5)
    for k in range(300):
        pose = Pose(*rng.uniform(-50, 50, 2), rng.uniform(-7, 7))
        fp = Footprint.rectangle(rng.uniform(0.3, 2.0), rng.uniform(0.3, 1.0), 0.2)
        m = LineMotion(pose, rng.uniform(0, 9), int(rng.choice([-1, 1]))) if k % 2 else \
            ArcMotion(pose, rng.uniform(0, 9), int(rng.choice([-1, 1])), int(rng.choice([-1, 1])), rng.uniform(0.2, 4))
        a = rng.normal(size=(2, 2))
        e = Ellipse.from_axes(pose.position + rng.normal(size=2), rng.uniform(0.5, 6, 2), rng.uniform(0, 3),
                              depth=40.0) if k % 3 else Ellipse(a @ a.T + np.eye(2), [1e12, -1e12], 1e12)
        at, value = _end_vertices(m, fp), _end_value(e, m, fp)
        for s in rng.uniform(0, 10, 5):
            t = m.truncated(s)
            before = fp.at(t.end) if isinstance(m, ArcMotion) else fp.at(m.start) + t.length * m.direction
            assert np.array_equal(at(s), before), (k, s)
            with np.errstate(all="ignore"):
                want = e(at(s)).max()
            got = value(s)
            assert got == want or (math.isnan(got) and math.isnan(want)), (k, s, got, want)
