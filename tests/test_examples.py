import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_monitor_example_runs(capsys):
    runpy.run_path(str(EXAMPLES / "monitor_in_another_planner.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "step: SAFE" in out and "may drive" in out


def test_example_scene_file_solves(tmp_path):
    from rawsafe.cli import main

    assert main(["filter", str(EXAMPLES / "wall_with_gap.json"), "--out", str(tmp_path)]) == 0


def test_strategy_worlds_example_draws(tmp_path):
    runpy.run_path(str(EXAMPLES / "strategy_worlds.py"), run_name="not_main")["main"](str(tmp_path / "w.png"))
    assert (tmp_path / "w.png").stat().st_size > 10_000


def test_fov_width_example_runs_a_full_circle_episode():
    one = runpy.run_path(str(EXAMPLES / "fov_width.py"), run_name="not_main")["one"]
    row = one("convex", 0, 180.0)
    assert row["status"] == "reached" and row["half_angle_deg"] == 180.0


def test_a_foreign_planner_certifies_its_episode_and_the_log_verifies(tmp_path):
    from rawsafe.cli import main

    log = tmp_path / "log.jsonl"
    run = runpy.run_path(str(EXAMPLES / "foreign_planner_certified.py"), run_name="not_main")["main"]
    assert run(str(log)) == "certified"
    assert main(["verify", str(log), "--require", "sound"]) == 0


def test_point_cloud_to_certified_motion_example():
    """The README's ten lines: a certified ellipse from a cloud, a certified prefix of an arc at 0.5 m/s."""
    ns = runpy.run_path(str(EXAMPLES / "point_cloud_to_certified_motion.py"), run_name="not_main")
    assert ns["result"].verdict.safe and ns["verdict"].safe and 0 < ns["T"] <= 4.0
    assert ns["cert"]["kind"] == "motion"


def test_ompl_plans_and_rawsafe_certifies_example():
    pytest.importorskip("ompl")
    certified, length = runpy.run_path(str(EXAMPLES / "ompl_plans_rawsafe_certifies.py"), run_name="not_main")["main"]()
    assert certified and length > 4.0


def test_audit_a_recorded_run_example(tmp_path):
    """An episode recorded into a ROS 2 bag (scans, odometry) and audited from the bag alone: every step certified."""
    pytest.importorskip("rosbags")
    summary = runpy.run_path(str(EXAMPLES / "audit_a_recorded_run.py"), run_name="not_main")["main"](tmp_path / "run")
    assert summary["all_certified"] and summary["steps"] >= summary["cycles driven"] > 10


def test_shapely_world_example():
    pytest.importorskip("shapely")
    status, skipped, area = runpy.run_path(str(EXAMPLES / "shapely_world.py"), run_name="not_main")["main"]()
    assert status == "reached" and len(skipped) == 2 and area > 16.0
