import json
import subprocess
import sys

import numpy as np
import pytest

from rawsafe import ArcMotion, InvalidArgument, Pose, certificate, check_motion, check_step, verify_certificate
from rawsafe.cli import main
from rawsafe.core.certificate import exact_decimal


def roundtrip(cert):
    return json.loads(json.dumps(cert))


def test_exact_decimal_is_lossless():
    for x in (0.1, -1e-300, 5e-324, 12345.678, 2.0**60):
        s = exact_decimal(x)
        assert float(s) == x
    assert exact_decimal(0.1).startswith("0.1000000000000000055511151231257827")


def test_step_certificate_roundtrip(tilted, unit_square):
    v = check_step(tilted, unit_square, Pose(0.1, 0.0, 0.2), [[3.0, 1.0], [0.0, 3.0]])
    assert v.safe
    res = verify_certificate(roundtrip(certificate(v)))
    assert res.valid, res.problems


def test_motion_certificate_roundtrip(tilted, unit_square):
    v = check_motion(tilted, unit_square, [ArcMotion(Pose(0, 0, 0), 1.0)])
    assert verify_certificate(roundtrip(certificate(v))).valid


def test_tampered_obstacle_is_a_violation(tilted, unit_square):
    cert = roundtrip(certificate(check_step(tilted, unit_square, Pose(0, 0, 0), [[3.0, 1.0]])))
    cert["obstacles"][0] = ["1.0", "1.0"]
    res = verify_certificate(cert)
    assert not res.valid
    assert any(p.startswith("obstacles_outside failed: margin") for p in res.problems)


def test_tampered_vertices_are_caught(tilted, unit_square):
    cert = roundtrip(certificate(check_step(tilted, unit_square, Pose(0, 0, 0), [])))
    cert["vertices"][0] = ["0.375", "0.375"]  # a smaller body than the footprint at the pose
    res = verify_certificate(cert)
    assert not res.valid and any("vertices_match_pose" in p for p in res.problems)


def test_unsafe_verdict_certificate_is_invalid(disc9, unit_square):
    cert = certificate(check_step(disc9, unit_square, Pose(0, 0, 0), [[1.0, 0.0]]))
    assert cert["verdict"] == "unsafe"
    assert not verify_certificate(roundtrip(cert)).valid


@pytest.mark.parametrize("mutate,field", [
    (lambda c: c.pop("ellipse"), "ellipse"),
    (lambda c: c["ellipse"].__setitem__("r", "nan"), "ellipse.r"),
    (lambda c: c["ellipse"].__setitem__("P", [["1", "2"], ["2", "1"]]), "ellipse.P"),
    (lambda c: c.__setitem__("obstacles", [["1", "x"]]), "obstacles[0][1]"),
    (lambda c: c.__setitem__("kind", "teleport"), "kind"),
    (lambda c: c.__setitem__("format", "other"), "format"),
    (lambda c: c["ellipse"].__setitem__("q", ["0.1000000000000000000000001", "0"]), "ellipse.q[0]"),
])
def test_malformed_certificates_name_the_field(tilted, unit_square, mutate, field):
    cert = roundtrip(certificate(check_step(tilted, unit_square, Pose(0, 0, 0), [[3.0, 1.0]])))
    mutate(cert)
    with pytest.raises(InvalidArgument) as info:
        verify_certificate(cert)
    assert info.value.field == field


def test_verify_cli_exit_codes(tmp_path, tilted, unit_square, capsys):
    good = certificate(check_step(tilted, unit_square, Pose(0, 0, 0), [[3.0, 1.0]]))
    (tmp_path / "good.json").write_text(json.dumps(good))
    assert main(["verify", str(tmp_path / "good.json")]) == 0
    bad = roundtrip(good)
    bad["obstacles"][0] = ["0.5", "0.0"]
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    assert main(["verify", str(tmp_path / "bad.json")]) == 1
    assert "obstacles_outside failed: margin" in capsys.readouterr().out
    broken = roundtrip(good)
    del broken["footprint"]
    (tmp_path / "broken.json").write_text(json.dumps(broken))
    assert main(["verify", str(tmp_path / "broken.json")]) == 2
    assert "footprint" in capsys.readouterr().err
    log = "\n".join(json.dumps({"step": k, "certificates": [good]}) for k in range(3))
    (tmp_path / "log.jsonl").write_text(log)
    assert main(["verify", str(tmp_path / "log.jsonl")]) == 2    # lines of steps without a header: no certificates


def test_verify_command_runs_as_a_module(tmp_path, tilted, unit_square):
    cert = certificate(check_step(tilted, unit_square, Pose(0, 0, 0), [[3.0, 1.0]]))
    (tmp_path / "c.json").write_text(json.dumps(cert))
    out = subprocess.run([sys.executable, "-m", "rawsafe", "verify", str(tmp_path / "c.json")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    np.testing.assert_equal("all valid" in out.stdout, True)


def test_a_certificate_is_decided_on_its_numbers_as_written(tmp_path):
    """A JSON number that only rounds to a double (-8.9999999999999999999 -> -9.0, 1e-400 -> 0.0) is refused,
    never decided as the double a parser makes of it."""
    import json

    from rawsafe import Ellipse, Footprint, Pose, certificate, check_step
    from rawsafe.cli import main

    v = check_step(Ellipse([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], -9.0), Footprint.square(1.0), Pose(0, 0, 0),
                   [[3.5, 0.0]])
    text = json.dumps(certificate(v))
    ok = tmp_path / "ok.json"
    ok.write_text(text)
    assert main(["verify", str(ok)]) == 0
    for literal in ("-8.9999999999999999999", "-9.0000000000000000001", "1e-400", "-90e-0000000000000000000002"):
        bad = tmp_path / "bad.json"
        bad.write_text(text.replace('"r": "-9"', f'"r": {literal}', 1))
        assert '"r": "-9"' in text and main(["verify", str(bad)]) == 2, literal
    exact = tmp_path / "exact.json"
    exact.write_text(text.replace('"r": "-9"', '"r": -9.0', 1))     # exactly a double: accepted as a number
    assert main(["verify", str(exact)]) == 0


def test_a_turn_on_the_spot_is_certified_and_re_decided():
    import json
    import math

    from rawsafe import Ellipse, Footprint, Pose, certificate, check_motion, safe_duration, verify_certificate
    from rawsafe.core.motion import TurnMotion

    body = Footprint.rectangle(1.0, 0.4, 0.5)
    e = Ellipse([[4.0, 0.0], [0.0, 9.0]], [0.0, 0.0], -1.45)       # long along x: turning takes it out
    turn = TurnMotion(Pose(0.0, 0.0, 0.0), math.pi / 2, 1)
    assert not check_motion(e, body, turn).safe
    T, v = safe_duration(e, body, turn, t_max=10.0)
    assert v.safe and 0 < T < math.pi / 2 and v.inputs["motions"][0].angle == T
    cert = json.loads(json.dumps(certificate(v)))
    assert cert["motions"][0]["kind"] == "turn" and verify_certificate(cert).valid
    cert["motions"][0]["angle"] = "1.5"                               # a longer turn than the one decided
    assert not verify_certificate(cert).valid


def test_a_certificate_outside_the_scene_constructors_domain_is_malformed(tilted, unit_square):
    """Issue 35: an obstacle 1e5 m away, or the same obstacle twice, verified VALID though no scene holds them."""
    cert = roundtrip(certificate(check_step(tilted, unit_square, Pose(0, 0, 0), [[3.0, 1.0]])))
    far, twice = json.loads(json.dumps(cert)), json.loads(json.dumps(cert))
    far["obstacles"].append(["100000.0", "0.0"])
    twice["obstacles"].append(list(twice["obstacles"][0]))
    with pytest.raises(InvalidArgument, match=r"obstacles.*exceeds \|coordinate\|"):
        verify_certificate(far)
    with pytest.raises(InvalidArgument, match=r"obstacles.*same point"):
        verify_certificate(twice)
