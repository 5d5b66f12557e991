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
