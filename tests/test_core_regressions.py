"""Reproducers of the defects an independent exact oracle found in the trusted core, kept as regressions."""

import json
import math
import time

import mpmath
import numpy as np
import pytest

from rawsafe import (
    ArcMotion,
    Ellipse,
    Footprint,
    InvalidArgument,
    LineMotion,
    Pose,
    certificate,
    check_motion,
    check_step,
    check_transition,
    safe_duration,
    verify_certificate,
)
from rawsafe.cli import main
from rawsafe.core.motion_check import motion_geometry


def roundtrip(cert):
    return json.loads(json.dumps(cert))


def covered(g, length, radius):
    """Does the checked arc (pieces rotations by 2 atan(half_tan)) cover length / radius, i.e. half_tan >=
    tan(length / (2 pieces radius))?  60-digit interval arithmetic (mpmath)."""
    mpmath.iv.dps = 60
    half = mpmath.iv.mpf(length) / (mpmath.iv.mpf(radius) * 2 * g.pieces)
    return bool(mpmath.iv.mpf(g.half_tan) >= mpmath.iv.tan(half).b)


def test_the_checked_arc_covers_the_driven_one_where_the_half_tangent_is_near_one():
    arc = ArcMotion(Pose(0, 0, 0), 9.842325208315257, 1, 1, 2.088606277895137)
    assert covered(motion_geometry(Footprint.square(1.0), arc), arc.length, arc.turning_radius)
    rng = np.random.default_rng(19)
    for pieces in (1, 2, 3, 4):
        for _ in range(60):
            radius = float(rng.uniform(0.5, 3.0))
            length = radius * pieces * math.pi / 2 * (1 - float(rng.uniform(0, 1e-12)))   # tan(theta / 2n) ~ 1
            g = motion_geometry(Footprint.square(1.0), ArcMotion(Pose(1, 2, 0.3), length, 1, -1, radius))
            assert g.pieces <= 4 and g.half_tan <= 1.0 and covered(g, length, radius)


def test_full_turns_are_checked_as_the_circle_and_their_certificates_verify():
    e, fp = Ellipse(np.eye(2), [0.0, 0.0], -400.0), Footprint.square(1.0)
    v = check_motion(e, fp, [ArcMotion(Pose(0, -5, 0), 110, 1, 1, 1.0)])     # 17.5 turns
    assert v.safe and v.inputs["geometries"][0].pieces == 4 and v.inputs["geometries"][0].half_tan == 1.0
    assert verify_certificate(roundtrip(certificate(v))).valid


def test_a_tiny_turning_radius_is_refused_and_the_smallest_accepted_one_answers_fast():
    with pytest.raises(InvalidArgument, match="turning_radius"):
        ArcMotion(Pose(0, 0, 0), 1, 1, 1, 1e-320)
    t0 = time.perf_counter()
    tight = ArcMotion(Pose(0, 0, 0), 1, 1, 1, 1e-3)
    v = check_motion(Ellipse(np.eye(2), [0.0, 0.0], -9.0), Footprint.square(1.0), tight)
    assert v.safe and time.perf_counter() - t0 < 2.0


def test_arcs_whose_maximum_touches_zero_are_decided():
    """Rotation about (0, 1) keeps (+-0.5, -0.5) on |x - (0, 1)|^2 = 2.5: f = 0 along the whole arc (safe), and
    one ulp of r higher it is > 0 (unsafe); Bernstein subdivision alone said 'undecided' for the first."""
    arc = ArcMotion(Pose(0.0, 0.0, 0.0), 1.0, 1, 1, 1.0)
    assert check_motion(Ellipse(np.eye(2), [0.0, -2.0], -1.5), Footprint.square(1.0), arc).safe
    assert not check_motion(Ellipse(np.eye(2), [0.0, -2.0], math.nextafter(-1.5, 0.0)), Footprint.square(1.0), arc).safe


def test_continuity_is_re_decided_by_verify():
    e, fp = Ellipse(np.eye(2), [0.0, 0.0], -100.0), Footprint.square(1.0)
    a = LineMotion(Pose(0, 0, 0), 1.0)
    cert = roundtrip(certificate(check_motion(e, fp, [a, LineMotion(a.end, 1.0)])))
    assert verify_certificate(cert).valid
    gapped = roundtrip(cert)
    gapped["motions"][1]["start"][0] = 1.05                           # a 5 cm jump, recorded as continuous
    gapped["geometries"][1]["vertices"] = certificate(check_motion(
        e, fp, [LineMotion(Pose(1.05, 0, 0), 1.0)]))["geometries"][0]["vertices"]
    res = verify_certificate(gapped)
    assert not res.valid and any("motion_continuous" in p for p in res.problems)
    flipped = roundtrip(cert)
    flipped["checks"][0]["passed"] = False
    res = verify_certificate(flipped)
    assert not res.valid and any("recorded as failed but re-decided as passed" in p for p in res.problems)


def test_a_recorded_vertex_never_decides_the_verdict():
    """A vertex moved 5e-10 m across f = -1 (within the old 1e-9 m tolerance) is rejected."""
    e = Ellipse(np.eye(2), [0.0, 0.0], -1.5)                          # corners of the unit square at f = -1
    cert = roundtrip(certificate(check_step(e, Footprint.square(1.0), Pose(0, 0, 0), [])))
    assert verify_certificate(cert).valid
    cert["vertices"][0] = [0.5 + 5e-10, 0.5]
    res = verify_certificate(cert)
    assert not res.valid and any("vertices_match_pose" in p for p in res.problems)


@pytest.mark.parametrize("mutate,field", [
    (lambda c: c.pop("version"), "version"),
    (lambda c: c.pop("checks"), "checks"),
    (lambda c: c.pop("exact_checks"), "exact_checks"),
    (lambda c: c.__setitem__("version", "one"), "version"),
    (lambda c: c.__setitem__("version", 999), "version"),
    (lambda c: c.__setitem__("version", True), "version"),
    (lambda c: c["checks"].__setitem__(0, "x"), "checks[0]"),
    (lambda c: c["checks"][0].__setitem__("passed", "yes"), "checks[0].passed"),
    (lambda c: c["checks"][0].__setitem__("name", [1]), "checks[0].name"),
    (lambda c: c.__setitem__("checks", 5), "checks"),
    (lambda c: c.__setitem__("checks", None), "checks"),
    (lambda c: c["geometries"][0].__setitem__("pieces", True), "geometries[0].pieces"),
    (lambda c: c["geometries"][0].__setitem__("sense", True), "geometries[0].sense"),
    (lambda c: c["geometries"][0].__setitem__("pieces", 71), "geometries[0].pieces"),
    (lambda c: c.__setitem__("extra", 1), "extra"),
    (lambda c: c["ellipse"].__setitem__("r", 10**5000), "ellipse.r"),
    (lambda c: c["motions"][0].__setitem__("gear", 2), "motions[0].gear"),
])
def test_malformed_arc_certificates_are_refused_naming_the_field(mutate, field):
    e, fp = Ellipse(np.eye(2), [0.0, 0.0], -100.0), Footprint.square(1.0)
    cert = roundtrip(certificate(check_motion(e, fp, [ArcMotion(Pose(0, 0, 0), 1.0)])))
    mutate(cert)
    with pytest.raises(InvalidArgument) as info:
        verify_certificate(cert)
    assert info.value.field == field


@pytest.mark.parametrize("content", [
    b"\xff\xfe not utf-8", b"[" * 100000, b'{"format": 1' + b"1" * 5000 + b"}", b"",
    b'{"format": "rawsafe-certificate", "checks": null}', b"not json at all",
])
def test_verify_never_prints_a_traceback(tmp_path, capsys, content):
    f = tmp_path / "x.json"
    f.write_bytes(content)
    assert main(["verify", str(f)]) == 2
    err = capsys.readouterr().err
    assert str(f) in err or "certificate" in err or "kind" in err or "format" in err
    assert "Traceback" not in err


def test_verify_a_folder_or_a_missing_file_exits_2(tmp_path, capsys):
    assert main(["verify", str(tmp_path)]) == 2
    assert "folder" in capsys.readouterr().err
    assert main(["verify", str(tmp_path / "missing.json")]) == 2
    assert "cannot be read" in capsys.readouterr().err


@pytest.mark.parametrize("t_max", [math.nan, -1.0, "1", None, math.inf])
def test_safe_duration_refuses_a_bad_t_max(t_max):
    with pytest.raises(InvalidArgument, match="t_max"):
        safe_duration(Ellipse(np.eye(2), [0.0, 0.0], -9.0), Footprint.square(1.0), [LineMotion(Pose(0, 0, 0), 1.0)],
                      t_max=t_max)


def test_wrong_python_types_are_invalid_arguments():
    e, fp, pose = Ellipse(np.eye(2), [0.0, 0.0], -9.0), Footprint.square(1.0), Pose(0, 0, 0)
    calls = [
        (lambda: check_step(e, fp, (0, 0, 0), []), "pose"),
        (lambda: LineMotion((0, 0, 0), 1.0), "start"),
        (lambda: check_step(e, [[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5]], pose, []), "footprint"),
        (lambda: check_step({"P": [[1, 0], [0, 1]]}, fp, pose, []), "ellipse"),
        (lambda: check_transition(e, None, fp, pose), "next_ellipse"),
        (lambda: certificate(None), "verdict"),
        (lambda: check_motion(e, fp, "line"), "motions"),
    ]
    for call, field in calls:
        with pytest.raises(InvalidArgument) as info:
            call()
        assert info.value.field == field
    assert check_motion(e, fp, LineMotion(pose, 1.0)).safe          # a bare motion is one segment


def test_safe_duration_is_within_the_tolerance_of_the_first_crossing():
    """A line leaving the disc of radius 3: the first crossing is known in closed form (the oracle property
    checks arcs and grazing crossings)."""
    e, fp = Ellipse(np.eye(2), [0.0, 0.0], -9.0), Footprint.square(1.0)
    T, v = safe_duration(e, fp, [LineMotion(Pose(0, 0, 0), 5.0)], t_max=5.0)
    crossing = math.sqrt(9 - 0.25) - 0.5                              # corner (0.5 + s, 0.5) reaches radius 3
    assert v.safe and crossing * (1 - 1e-6) <= T <= crossing


# ----------------------------------------------------------------------------- round three
def _certified_length(verdict):
    from fractions import Fraction

    return sum((Fraction(m.length) for m in verdict.inputs["motions"]), Fraction(0))


def test_safe_duration_at_another_speed_never_passes_t_max_or_the_certified_length():
    from fractions import Fraction

    e = Ellipse([[1, 0], [0, 1]], [0, 0], -67600.0)
    fp = Footprint([[46, 224], [44.8, 223.2], [44.8, 222]])
    T, v = safe_duration(e, fp, [LineMotion(Pose(0, 0, 0), 129.0)], t_max=12.285714285714285, speed=7.0)
    assert v.safe and T <= 12.285714285714285 and Fraction(T) * 7 <= _certified_length(v)
    T, v = safe_duration(e, fp, [LineMotion(Pose(0, 0, 0), 129.0)], t_max=0.7, speed=5e-324)
    assert T <= 0.7 and Fraction(T) * Fraction(5e-324) <= _certified_length(v)
    rng = np.random.default_rng(3)
    disc = Ellipse(np.eye(2), [0.0, 0.0], -16.0)
    for _ in range(300):
        t_max, speed = float(rng.uniform(0.01, 20)), float(10 ** rng.uniform(-6, 3))
        T, v = safe_duration(disc, Footprint.square(1.0), [LineMotion(Pose(0, 0, rng.uniform(-3, 3)), 10.0)],
                             t_max=t_max, speed=speed)
        assert v.safe and T <= t_max and Fraction(T) * Fraction(speed) <= _certified_length(v)


def test_safe_duration_refuses_a_chain_with_a_gap():
    e = Ellipse(np.eye(2), [0.0, 0.0], -100.0)
    with pytest.raises(InvalidArgument, match="segment 1 does not start where segment 0 ends"):
        safe_duration(e, Footprint.square(1.0), [LineMotion(Pose(0, 0, 0), 1.0), LineMotion(Pose(2, 0, 0), 1.0)])


def test_a_chain_ending_a_hair_past_the_domain_edge_is_continuous():
    a = LineMotion(Pose(9999.0, 0.0, 1e-300), 1.0 + 2e-12)       # ends 2e-12 m past |x| <= 1e4
    b = LineMotion(Pose(1e4, 0.0, 1e-300), 0.0)
    assert check_motion(Ellipse(np.eye(2), [-2e4, 0.0], 1e8 - 100.0), Footprint.square(1.0), [a, b]).check(
        "motion_continuous").passed


@pytest.mark.parametrize("make", [
    lambda: Pose(10**400, 0.0, 0.0), lambda: Pose(0.0, 0.0, __import__("fractions").Fraction(10**400)),
    lambda: Ellipse([[10**400, 0], [0, 1]], [0, 0], -1.0), lambda: Ellipse(np.eye(2), [0, 0], -(10**400)),
    lambda: Footprint([[10**400, 0], [0, 1], [1, 1]]), lambda: LineMotion(Pose(0, 0, 0), 10**400),
    lambda: ArcMotion(Pose(0, 0, 0), 1.0, 1, 1, 10**400), lambda: Footprint.square(10**400),
    lambda: Ellipse.from_axes([0, 0], [10**400, 1]), lambda: Footprint.circle(1.0, sides=10**400),
    lambda: safe_duration(Ellipse(np.eye(2), [0, 0], -4.0), Footprint.square(1.0), LineMotion(Pose(0, 0, 0), 1.0),
                          t_max=10**400),
    lambda: safe_duration(Ellipse(np.eye(2), [0, 0], -4.0), Footprint.square(1.0), LineMotion(Pose(0, 0, 0), 1.0),
                          speed=10**400),
    lambda: Footprint.from_nav2("[" * 100_000 + "]" * 100_000),
])
def test_numbers_beyond_the_doubles_are_invalid_arguments(make):
    with pytest.raises(InvalidArgument):
        make()


def test_from_axes_terminates_on_tiny_axes():
    import subprocess
    import sys

    code = ("from rawsafe import Ellipse, InvalidArgument\n"
            "for ab in ([1e-170, 1.0], [1e-200, 1e-200], [5e-324, 1.0]):\n"
            "    try:\n        Ellipse.from_axes([0.0, 0.0], ab)\n    except InvalidArgument:\n        pass\n"
            "    else:\n        raise SystemExit(3)\n")
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0


def test_footprints_are_normalised_not_refused():
    square = [[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5]]
    midpoints = [[0.5, 0.5], [0.0, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.0, -0.5], [0.5, -0.5], [0.5, 0.0]]
    ring = square + [square[0]]                                     # shapely's exterior.coords
    for vertices in (midpoints, ring):
        assert Footprint(vertices).vertices.tolist() == square
    with pytest.raises(InvalidArgument, match="spike"):
        Footprint([[1, 1], [-1, 1], [2, 1], [-1, -1]])
    with pytest.raises(InvalidArgument, match="winds 2 times"):      # a pentagram: every turn left
        Footprint([[math.cos(a), math.sin(a)] for a in np.arange(5) * 4 * math.pi / 5])


def _strictly_convex_by_every_edge(v):
    """The definition the O(n) test replaces: every vertex strictly left of every edge it is not on (exact)."""
    from fractions import Fraction

    F = [(Fraction(a), Fraction(b)) for a, b in v]
    n = len(F)
    area = sum(F[i][0] * F[(i + 1) % n][1] - F[(i + 1) % n][0] * F[i][1] for i in range(n))
    if area < 0:
        F = F[::-1]
    for i in range(n):
        (ax, ay), (bx, by) = F[i], F[(i + 1) % n]
        for j in range(n):
            if j not in (i, (i + 1) % n) and (bx - ax) * (F[j][1] - ay) - (by - ay) * (F[j][0] - ax) <= 0:
                return False
    return True


def test_the_linear_convexity_test_agrees_with_the_definition():
    rng = np.random.default_rng(11)
    agreed = 0
    for _ in range(3000):
        n = int(rng.integers(3, 9))
        if rng.random() < 0.5:       # near-convex: points on a circle, some jittered or shuffled
            a = np.sort(rng.uniform(0, 2 * math.pi, n))
            v = np.stack([np.cos(a), np.sin(a)], 1) * rng.uniform(0.5, 2, (n, 1))
            if rng.random() < 0.3:
                v = v[rng.permutation(n)]
        else:
            v = rng.integers(-3, 4, (n, 2)).astype(float)
        if len({tuple(p) for p in v.tolist()}) < n:
            continue
        expected = _strictly_convex_by_every_edge(v.tolist())
        try:
            got = Footprint(v).vertices.shape[0] == n      # no vertex dropped as collinear
        except InvalidArgument:
            got = False
        assert got == expected, v.tolist()
        agreed += 1
    assert agreed > 2000


def test_a_footprint_of_4096_vertices_is_built():
    fp = Footprint.circle(0.3, sides=4096)
    assert len(fp.vertices) == 4096 and fp.inradius >= 0.3 * (1 - 1e-9)


@pytest.mark.parametrize("semi_axes", [[1e200, 1.0], [10**300, 1.0], [1.0, 2e6]])
def test_semi_axes_beyond_the_coefficients_are_invalid_arguments(semi_axes):
    """Issue 35: a semi-axis of 1e200 raised OverflowError (max(a, b)^2 in floats) instead of a typed error."""
    from rawsafe import Ellipse

    with pytest.raises(InvalidArgument, match="semi_axes"):
        Ellipse.from_axes([0.0, 0.0], semi_axes)
