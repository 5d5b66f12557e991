"""Worlds that break the sound mode's sensor assumption S(alpha, w) are named and refused in sound mode."""

import json
import math

import numpy as np
import pytest

from rawsafe import InvalidArgument, Pose
from rawsafe.cli import main
from rawsafe.core.known_free import SensorAssumption
from rawsafe.experiments.suites import SUITES, build_suite
from rawsafe.planning import PlannerConfig, run_episode
from rawsafe.world import Circle, Polygon, World, sensor_assumption_violations
from rawsafe.world.assumption import convex_pieces, convex_width, interior_angles

SPIKE = Polygon([[6.0, -1.0], [7.0, -1.0], [6.5, -1.0 + 0.5 / math.tan(math.radians(1.5))]])   # a 3 deg tip
THIN_WALL = Polygon([[3.0, 3.0], [9.0, 3.0], [9.0, 3.01], [3.0, 3.01]])                          # 1 cm wide
S = SensorAssumption()


def _area(v: np.ndarray) -> float:
    return 0.5 * abs(float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])))


def test_a_spike_a_thin_wall_and_a_thin_post_are_named():
    world = World((-5, -5, 20, 20), (SPIKE, THIN_WALL, Circle([12.0, 12.0], 0.01), Circle([15.0, 5.0], 0.5)))
    bad = sensor_assumption_violations(world, S)
    assert [b.index for b in bad] == [0, 1, 2]
    assert "3 deg" in bad[0].reason and "0.01 m wide" in bad[1].reason and "disc 0.02 m wide" in bad[2].reason


def test_the_paper_worlds_meet_the_assumption():
    for name in SUITES:
        assert sensor_assumption_violations(build_suite(name).world, S) == [], name


def test_a_non_convex_polygon_is_checked_piece_by_piece():
    """An L (its reflex corner cut into two convex pieces of the same area) passes; an L whose arm is 1 cm
    thick is reported (no piece of it can be 5 cm wide), though every vertex angle is 90 or 270 degrees."""
    ell = np.array([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]], float)
    pieces = convex_pieces(ell)
    assert len(pieces) == 2 and abs(sum(_area(p) for p in pieces) - _area(ell)) < 1e-12
    assert all((interior_angles(p) <= math.pi + 1e-12).all() for p in pieces)
    assert sensor_assumption_violations(World((-5, -5, 10, 10), (Polygon(ell),)), S) == []
    thin = np.array([[0, 0], [4, 0], [4, 0.01], [1, 0.01], [1, 4], [0, 4]], float)
    bad = sensor_assumption_violations(World((-5, -5, 10, 10), (Polygon(thin),)), S)
    assert len(bad) == 1 and bad[0].index == 0 and "convex piece" in bad[0].reason
    assert convex_width(np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)) == pytest.approx(1.0)


def test_the_sound_mode_refuses_such_a_world_unless_told_otherwise():
    world = World((-5, -5, 20, 20), (SPIKE,))
    with pytest.raises(InvalidArgument, match=r"world.obstacles\[0\].*3 deg.*check_sensor_assumption=False"):
        run_episode(world, Pose(0, 0, 0), [10, 8], PlannerConfig(max_steps=2))
    res = run_episode(world, Pose(0, 0, 0), [10, 8], PlannerConfig(max_steps=2, check_sensor_assumption=False))
    assert len(res.steps) >= 1 and res.steps[0].assumptions["world_meets_sensor_assumption"] == "not checked"
    run_episode(world, Pose(0, 0, 0), [10, 8], PlannerConfig(mode="paper", max_steps=2))   # no such claim


def test_the_cli_names_the_file_and_the_obstacle(tmp_path, capsys):
    path = tmp_path / "spike.json"
    world = {"bounds": [-5, -5, 20, 20], "obstacles": [{"polygon": SPIKE.vertices.tolist()}]}
    path.write_text(json.dumps({"world": world, "start": [0, 0, 0], "goal": [10, 8], "params": {"max_steps": 2}}))
    assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "world.obstacles[0]" in err and "Traceback" not in err
    assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "out"), "--ignore-sensor-assumption"]) in (0, 1)
