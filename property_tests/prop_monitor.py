"""Monitor properties: verdicts and margins agree with an exact rational recomputation."""

from fractions import Fraction

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from rawsafe.core import certificate, check_motion, check_step, exact, verify_certificate
from rawsafe.core.motion_check import motion_geometry
from rawsafe.testing.strategies import convex_footprints as footprints
from rawsafe.testing.strategies import ellipses, motions, points, poses


def exact_f(e, p):
    return exact.quadric_value(*e.exact_coefficients(), Fraction(float(p[0])), Fraction(float(p[1])))


@given(ellipses(min_eig=-0.5), footprints(), poses, points())
def test_step_verdict_matches_exact_recomputation(e, fp, pose, obstacles):
    v = check_step(e, fp, pose, obstacles)
    verts = fp.at(pose)
    p11, p12, p22 = (Fraction(float(x)) for x in (e.P[0, 0], e.P[0, 1], e.P[1, 1]))
    geq_i = p11 >= 1 and p22 >= 1 and (p11 - 1) * (p22 - 1) - p12 * p12 >= 0
    assert v.check("ellipse_well_formed").passed == geq_i
    assert v.check("footprint_in_level_-1").passed == all(exact_f(e, w) <= -1 for w in verts)
    assert v.check("footprint_in_level_0").passed == all(exact_f(e, w) <= 0 for w in verts)
    assert v.check("obstacles_outside").passed == all(exact_f(e, z) >= 1 for z in obstacles)
    assert v.check("level_set_gap").passed == (e.exact_schur() <= -1)
    # margins are the float values of the same quantities
    np.testing.assert_allclose(v.check("footprint_in_level_0").margin, -float(max(exact_f(e, w) for w in verts)),
                               rtol=1e-9, atol=1e-9)
    if len(obstacles):
        np.testing.assert_allclose(v.check("obstacles_outside").margin,
                                   float(min(exact_f(e, z) for z in obstacles)) - 1, rtol=1e-9, atol=1e-9)
    assert v.safe == all(c.passed for c in v.checks)
    if v.safe:
        assert verify_certificate(certificate(v)).valid


@given(ellipses(), footprints(), motions())
def test_motion_verdict_matches_exact_sampling(e, fp, m):
    """Safe => f <= 0 at rational sample points of the very geometry checked, evaluated exactly;
    unsafe => some vertex gets within sampling distance of f = 0 or beyond (dense float profile)."""
    v = check_motion(e, fp, [m])
    g = motion_geometry(fp, m)
    prof = []
    for s in np.linspace(0.0, 1.0, 41):
        pose = m.pose_at(s * m.length)
        prof.append(float(e(fp.at(pose)).max()))
    if v.check("motion_inside").passed:
        F = e.exact_coefficients()
        P = ((F[0], F[1]), (None, F[2]))
        for w in g.vertices:
            if hasattr(g, "direction"):
                a, b, c = exact.line_coefficients(P, F[3:5], F[5], exact.to_fractions(w),
                                                   exact.to_fractions(g.direction))
                for t in (Fraction(k, 16) * Fraction(g.length) for k in range(17)):
                    assert a * t * t + b * t + c <= 0
            else:
                assert max(prof) <= 1e-9 * (1 + abs(e.r))
    else:
        dense = [float(e(fp.at(m.pose_at(s * m.length))).max()) for s in np.linspace(0.0, 1.0, 2001)]
        assert max(dense) > -1e-6 * (1 + abs(e.r))


@given(ellipses(), footprints(), motions(), st.floats(0.0, 3.0))
def test_safe_duration_is_certified(e, fp, m, t_max):
    from rawsafe import safe_duration

    start_inside = float(e(fp.at(m.start)).max()) <= 0
    T, v = safe_duration(e, fp, [m], t_max=t_max)
    assert 0.0 <= T <= min(t_max, m.duration) + 1e-12
    if start_inside and T > 0:
        assert v.safe
        prefix = m.truncated(T)
        dense = [float(e(fp.at(prefix.pose_at(s * prefix.length))).max()) for s in np.linspace(0, 1, 400)]
        assert max(dense) <= 1e-9 * (1 + abs(e.r))
