"""What a planner author uses: ellipses from axes, Nav2 footprints, speeds, trained weights."""

import json
import math

import numpy as np
import pytest

from rawsafe import Disc, Ellipse, Footprint, InvalidArgument, LineMotion, Pose, check_step, safe_duration
from rawsafe.cli import main
from rawsafe.core.checks import BODY_LEVEL


def test_an_ellipse_from_its_axes_has_them_and_passes_the_monitor():
    rng = np.random.default_rng(3)
    for _ in range(200):
        c, ab, angle = rng.uniform(-50, 50, 2), rng.uniform(0.5, 30, 2), rng.uniform(-7, 7)
        e = Ellipse.from_axes(c, ab, angle)
        assert np.allclose(sorted(e.semi_axes()), sorted(ab), rtol=1e-9) and np.allclose(e.centre, c, atol=1e-9)
        assert e.eigenvalues[0] == pytest.approx(1.0, rel=1e-9)          # the default depth: P's smaller eigenvalue 1
        major = np.array([math.cos(angle), math.sin(angle)]) * ab[0]
        assert abs(e(c + major)) <= 1e-7 * e.R1 ** 2                       # the first axis points along angle
        checks = {k.name: k.passed for k in check_step(e, Footprint.square(0.1), Pose(c[0], c[1], 0), []).checks}
        assert checks["ellipse_well_formed"]                                # P >= I, decided exactly
    far = Ellipse.from_axes([0.0, 0.0], [4.0, 3.0], depth=64.0)
    shrink = math.sqrt(1 - 1 / 64)
    assert np.allclose(far.semi_axes(), [4.0, 3.0]) and np.allclose(far.semi_axes(BODY_LEVEL), [4 * shrink, 3 * shrink])
    body = Footprint.square(1.0)
    assert check_step(Ellipse.from_axes([0.0, 0.0], [4.0, 3.0]), body, Pose(0, 0, 0), [[5.0, 0.0]]).safe


def test_from_axes_says_how_to_make_p_at_least_the_identity():
    with pytest.raises(InvalidArgument, match=r"depth.*max\(semi_axes\)\^2 = 16.*got 9"):
        Ellipse.from_axes([0.0, 0.0], [4.0, 3.0], depth=9.0)
    for bad in ([0.0, 3.0], [-1.0, 2.0], [math.nan, 1.0], [1.0]):
        with pytest.raises(InvalidArgument, match="semi_axes"):
            Ellipse.from_axes([0.0, 0.0], bad)
    with pytest.raises(InvalidArgument, match="centre"):
        Ellipse.from_axes([0.0, math.inf], [1.0, 1.0])


def test_nav2_footprints():
    fp = Footprint.from_nav2("[[0.5, 0.3], [0.5, -0.3], [-0.5, -0.3], [-0.5, 0.3]]")   # Nav2 writes clockwise
    assert sorted(map(tuple, fp.vertices.tolist())) == [(-0.5, -0.3), (-0.5, 0.3), (0.5, -0.3), (0.5, 0.3)]
    disc = Footprint.from_nav2(robot_radius=0.4)
    assert isinstance(disc, Disc) and disc.circumradius == disc.inradius == 0.4
    assert np.hypot(*disc.vertices.T).min() == pytest.approx(0.4 / math.cos(math.pi / 16), rel=1e-4)
    assert Footprint.from_nav2("[]", robot_radius=0.4).inradius >= 0.4           # empty footprint: the radius
    for bad, field in (("[[0, 0], [1]]", "footprint"), ("not a list", "footprint"), (None, "robot_radius")):
        with pytest.raises(InvalidArgument, match=field):
            Footprint.from_nav2(bad)
    with pytest.raises(InvalidArgument, match="sides"):
        Footprint.circle(0.3, sides=2)


def test_safe_duration_takes_the_speed():
    e, body = Ellipse.from_axes([0.0, 0.0], [5.0, 3.0]), Footprint.square(1.0)
    m = LineMotion(start=Pose(0.0, 0.0, 0.0), length=10.0)
    t1, v1 = safe_duration(e, body, m, t_max=10.0)
    t2, v2 = safe_duration(e, body, m, t_max=10.0, speed=2.0)
    assert 0 < t1 < 10 and t2 == pytest.approx(t1 / 2) and v1.safe and v2.safe
    t3, _ = safe_duration(e, body, m, t_max=1.0, speed=2.0)      # 1 s at 2 m/s is 2 m, inside
    assert t3 == pytest.approx(1.0)
    with pytest.raises(InvalidArgument, match="speed"):
        safe_duration(e, body, m, speed=0.0)


def test_run_drives_the_paper_agent_with_trained_weights(tmp_path, capsys):
    from rawsafe.planning.policy import shipped_weights_path

    weights = tmp_path / "w.json"
    weights.write_text(shipped_weights_path().read_text())
    out = tmp_path / "out"
    assert main(["run", "--weights", str(weights), "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["policy"] == "paper" and summary["weights"] == str(weights)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"features": ["x"], "weights": [1.0]}))
    assert main(["run", "--weights", str(bad), "--quiet", "--out", str(out)]) == 2
    assert f"{bad}: features" in capsys.readouterr().err
    assert main(["run", "--weights", str(weights), "--policy", "memory", "--quiet", "--out", str(out)]) == 2


def test_the_trajectory_figure_thins_the_cycles_and_marks_the_stop(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from rawsafe.planning import PlannerConfig, run_episode
    from rawsafe.viz import _spaced, plot_episode
    from rawsafe.world import Polygon, World

    assert _spaced(36, 6) == [0, 7, 14, 21, 28, 35] and _spaced(3, 6) == [0, 1, 2] and _spaced(0, 6) == []
    walled = World((0, 0, 12, 12), (Polygon([[6, 0], [7, 0], [7, 12], [6, 12]]),))
    cfg = PlannerConfig(max_steps=8)
    res = run_episode(walled, Pose(2, 6, 0), [10, 6], cfg)
    assert res.status != "reached"
    png = plot_episode(walled, res, tmp_path / "t.png", goal=[10, 6], fov=cfg.fov, footprint=cfg.footprint)
    assert png.stat().st_size > 20_000


def test_nav2_footprints_as_nav2_reads_them():
    """Numbers in any form a C++ stream reads; a non-convex footprint as its hull, said; the origin inside."""
    assert Footprint.from_nav2("[[.5, .3], [.5, -.3], [-.5, -.3], [-.5, .3]]").circumradius == \
        Footprint.from_nav2("[[0.5,0.3],[0.5,-0.3],[-0.5,-0.3],[-0.5,0.3]]").circumradius
    assert len(Footprint.from_nav2("[[+5e-1, 3.], [5.e-1, -3.0], [-.5, -3], [-0.5, 3]]").vertices) == 4
    notch = "[[0.5, 0.3], [0.1, 0.0], [0.5, -0.3], [-0.5, -0.3], [-0.5, 0.3]]"       # a notch at the front
    with pytest.warns(UserWarning, match="not convex: rawsafe certifies its convex hull"):
        hull = Footprint.from_nav2(notch)
    assert sorted(map(tuple, hull.vertices.tolist())) == [(-0.5, -0.3), (-0.5, 0.3), (0.5, -0.3), (0.5, 0.3)]
    with pytest.raises(InvalidArgument, match=r"does not contain the robot's reference point"):
        Footprint.from_nav2("[[1.5, 0.3], [1.5, -0.3], [0.5, -0.3], [0.5, 0.3]]")
    for bad in ("[[0, 0], [1, 0]]", "[[[0, 0]]]", "[[0, 0], [1, 0], [0, 1]", "[[a, 0]]"):
        with pytest.raises(InvalidArgument, match="footprint"):
            Footprint.from_nav2(bad)


def test_the_known_free_cell_follows_the_body_unless_given(tmp_path, capsys):
    """0.1 m cells for the paper's 1 m square, 0.05 m for a body of circumradius under 0.5 m (a TurtleBot3),
    the cell given (--known-cell, params.known_free_cell) otherwise; the log's grid is the one used."""
    import json

    from rawsafe import Footprint, InvalidArgument
    from rawsafe.cli import main
    from rawsafe.planning import PlannerConfig

    assert PlannerConfig().known_free_cell == 0.1
    tb3 = Footprint.from_nav2("[[-0.205, -0.155], [-0.205, 0.155], [0.077, 0.155], [0.077, -0.155]]")
    assert PlannerConfig(footprint=tb3).known_free_cell == 0.05
    assert PlannerConfig(footprint=tb3, known_free_cell=0.2).known_free_cell == 0.2
    for bad in (0.0, -0.1, True, "0.1", 2.0):
        with pytest.raises(InvalidArgument, match="known_free_cell"):
            PlannerConfig(known_free_cell=bad)
    assert main(["run", "--known-cell", "0.2", "--quiet", "--out", str(tmp_path)]) == 0
    assert "cells of 0.2 m" in capsys.readouterr().out
    header = json.loads((tmp_path / "steps.jsonl").read_text().splitlines()[0])
    assert header["known_free_grid"]["cell"] == 0.2
