"""The user's robot: a Nav2 footprint, a differential-drive base that turns on the spot, a real lidar's
geometry at its offset on the body -- from Python, scenario files and the command line, logs verifying."""

import json
import math

import pytest

from rawsafe import Footprint, InvalidArgument, Lidar
from rawsafe.cli import main
from rawsafe.core.episode import verify_episode
from rawsafe.core.motion import TurnMotion, motion_from_dict
from rawsafe.io import default_scenario_path, load_scenario
from rawsafe.planning import PlannerConfig, run_episode

#: a TurtleBot3's LDS as its LaserScan states it: from 0 rad every 1.0023 deg, 360 rays, 0.12 .. 3.5 m
LDS = Lidar(angle_min=0.0, angle_increment=math.radians(1.0023), count=360, range_min=0.12, range_max=3.5,
            offset=(-0.064, 0.0, 0.0))
WAFFLE = "[[-0.205, -0.155], [-0.205, 0.155], [0.077, 0.155], [0.077, -0.155]]"


def test_lidar_geometry_as_laserscans_state_it():
    assert LDS.full_circle and len(LDS.ray_angles) == 360
    assert LDS.trusted(0.05) == pytest.approx(0.05 / (2 * math.sin(math.radians(1.0023) / 2)), rel=1e-8)
    assert LDS.trusted(0.05) < 2 * 0.05 / math.radians(1.0023)          # the chord at that range is 5 cm
    gap = 2 * LDS.trusted(0.05) * math.sin(LDS.widest_gap / 2)
    assert gap <= 0.05                                                  # what KnownFree.add_scan checks
    irsim = Lidar(angle_min=-math.pi, angle_increment=2 * math.pi / 100, count=101, range_max=10.0)
    assert len(irsim.ray_angles) == 100 and irsim.full_circle          # the ray at +pi repeats -pi: left out
    front = Lidar(angle_min=-math.radians(135), angle_increment=math.radians(0.25), count=1081, range_max=30.0,
                  trusted_range=4.0)
    assert not front.full_circle and front.trusted(0.05) == 4.0
    assert front.waypoint_fov(0.05).radius == pytest.approx(4.0) and LDS.waypoint_fov(0.05).full_circle
    for bad in ({"count": 1}, {"angle_increment": 0.0}, {"range_min": 5.0}, {"offset": (0, 0)},
                {"trusted_range": 9.0}):
        with pytest.raises(InvalidArgument, match="lidar"):
            Lidar(**{"angle_min": 0.0, "angle_increment": 0.01, "count": 100, "range_max": 3.5, **bad})

    class Msg:                                                          # a LaserScan's fields
        angle_min, angle_increment, range_min, range_max, ranges = 0.0, math.radians(1.0023), 0.12, 3.5, [1.0] * 360

    assert Lidar.from_laserscan(Msg, offset=(-0.064, 0.0, 0.0)) == LDS


def _episode(**changes):
    sc = load_scenario(default_scenario_path())
    cfg = PlannerConfig.from_scenario(sc, "sound", "memory")
    cfg = type(cfg)(**{**cfg.__dict__, **changes})
    lines = []
    return run_episode(sc.world, sc.start, sc.goal, cfg, log=lines.append), lines


def test_a_diff_drive_base_turns_on_the_spot_in_a_log_that_verifies():
    res, lines = _episode(kinematics="diff-drive")
    turns = [m for s in res.steps for m in map(motion_from_dict, s.motions) if isinstance(m, TurnMotion)]
    v = verify_episode(lines)
    assert str(res.status) == "reached" and turns and v.verdict == "certified"
    assert dict(v.claims)["motions"].endswith(f"{len(turns)} turns on the spot")
    assert res.path_length == pytest.approx(sum(m.distance for s in res.steps for m in map(motion_from_dict,
                                                                                         s.motions)))


def test_a_turtlebot3_lidar_at_its_offset_is_accepted_in_sound_mode():
    res, lines = _episode(kinematics="diff-drive", lidar=LDS, footprint=Footprint.from_nav2(WAFFLE),
                          fov=LDS.waypoint_fov(0.05))
    v = verify_episode(lines)
    header = json.loads(lines[0])
    assert header["sensor"]["offset"] == [-0.064, 0.0] and header["sensor"]["max_range"] == LDS.trusted(0.05)
    assert v.verdict == "certified" and len(res.steps) > 5
    assert "at (-0.064, 0.0) m in the body frame" in dict(v.claims)["sensor"]
    moved = [json.loads(line) for line in lines]                        # the scans taken 10 cm further back
    moved[0]["sensor"]["offset"] = [-0.164, 0.0]
    from property_tests.episode_mutations import as_lines, reseal

    assert verify_episode(as_lines(reseal(moved))).verdict == "violated"


def test_the_robot_from_the_command_line_and_a_scenario_file(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["run", "--quiet", "--out", str(out), "--kinematics", "diff-drive", "--footprint", WAFFLE,
            "--lidar", "0", str(math.radians(1.0023)), "360", "0.12", "3.5", "--lidar-offset", "-0.064", "0", "0"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "diff-drive (lines, turns on the spot)" in printed and "lidar 360 rays" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"]["kinematics"] == "diff-drive" and len(summary["robot"]["footprint_m"]) == 4
    assert main(["verify", str(out / "steps.jsonl"), "--require", "sound"]) == 0
    doc = json.loads(default_scenario_path().read_text())
    (tmp_path / "world.json").write_text(json.dumps(doc["world"]))
    doc["world"] = "world.json"                                         # a world file next to the scenario
    doc["params"] = {"robot_radius": 0.2, "kinematics": "diff-drive", "max_steps": 8,
                     "lidar": {"angle_min": -math.pi, "angle_increment": math.radians(0.5), "count": 721,
                               "range_max": 6.0}}
    (tmp_path / "s.json").write_text(json.dumps(doc))
    assert main(["run", str(tmp_path / "s.json"), "--quiet", "--out", str(tmp_path / "s")]) in (0, 1)
    assert main(["verify", str(tmp_path / "s" / "steps.jsonl"), "--require", "sound"]) == 0
    for bad in (["--lidar-offset", "0", "0", "0"], ["--footprint", "[[1, 1]]"], ["--robot-radius", "-1"]):
        assert main(["run", "--quiet", "--out", str(tmp_path / "x"), *bad]) == 2, bad
    with pytest.raises(SystemExit):                                     # argparse: not one of the choices
        main(["run", "--quiet", "--kinematics", "hover"])
