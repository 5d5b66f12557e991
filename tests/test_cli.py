import json
import subprocess
import sys

import pytest

from rawsafe.cli import main


def test_filter_default_scene_writes_outputs(tmp_path, capsys):
    assert main(["filter", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "monitor  SAFE" in out and "optimal" in out
    for name in ("filter_result.json", "certificate.json", "filter.png"):
        assert (tmp_path / name).stat().st_size > 0
    doc = json.loads((tmp_path / "filter_result.json").read_text())
    assert len(doc["lambda"]) == 3025 and doc["solve"]["status"] == "optimal"
    assert main(["verify", str(tmp_path / "certificate.json")]) == 0


def test_filter_bad_scene_file_names_file_and_field(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"obstacles": [[1.0, "x"]], "goal": [3, 0]}))
    assert main(["filter", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "obstacles" in err
    bad.write_text(json.dumps({"obstacles": [], "goal": [3, 0], "fov": {"half_angle_deg": 181}}))
    assert main(["filter", str(bad), "--out", str(tmp_path)]) == 2
    assert "half_angle_deg" in capsys.readouterr().err
    bad.write_text("{not json")
    assert main(["filter", str(bad)]) == 2


def test_filter_infeasible_scene_stops_loudly(tmp_path, capsys):
    scene = tmp_path / "inside.json"
    scene.write_text(json.dumps({"obstacles": [[0.1, 0.1]], "goal": [3, 0]}))
    assert main(["filter", str(scene), "--out", str(tmp_path)]) == 1
    assert "STOP (fail safe)" in capsys.readouterr().err


def test_console_script_is_installed():
    out = subprocess.run([sys.executable, "-m", "rawsafe", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "filter" in out.stdout and "verify" in out.stdout


def test_bench_prints_a_table_with_ratios():
    from rawsafe.experiments import bench

    table = bench.run(repeats=1, monitor_repeats=2, progress=False, planner=False, map_table=False)
    filter_table, monitor_table, shield_table = table.split("\n\n")
    assert shield_table.startswith("| shield (0.5 deg lidar")
    assert "| 360 rays (180 deg): add_scan + filter | 300 |" in shield_table
    assert "| 720 rays (360 deg): add_scan + filter | 300 |" in shield_table
    assert filter_table.startswith("| obstacle points | structured (") and "\n| 1000 |" in filter_table
    assert monitor_table.startswith("| monitor check |") and "| step, 1000 points |" in monitor_table
    assert filter_table.count("\n") == 6 and "first call in a fresh process" in filter_table
    assert monitor_table.count("\n") == 6 and "| step, 1000 points, and the arc |" in monitor_table


def test_bench_times_steps_on_two_maps_side_by_side(capsys):
    from pathlib import Path

    from rawsafe.experiments.map_bench import floor_plan

    warehouse = str(Path(__file__).resolve().parent.parent / "examples" / "worlds" / "warehouse_map.yaml")
    assert main(["bench", "--maps", warehouse, warehouse, "--maps-only"]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].startswith("| map (TurtleBot3, sound mode) | episodes | steps | median ms per step |")
    assert table[2].startswith("| warehouse_map.yaml (20 x 12 m, 4 obstacles) | 5 (reached) |")
    assert table[4].startswith("large / small median step (same run): ")
    assert main(["bench", "--maps", warehouse, "nowhere.yaml"]) == 2
    plan = floor_plan(1165, 945, 7)                 # the building-sized floor: walls, doors, and free space
    assert plan.shape == (945, 1165) and 0.05 < (plan == 0).mean() < 0.5


def test_prove_prints_the_table(capsys):
    assert main(["prove"]) == 0
    out = capsys.readouterr().out
    assert "row_operations" in out and "overlap" in out and "0 failed" in out


def test_run_default_world_writes_a_log_that_verifies(tmp_path, capsys):
    assert main(["run", "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "status   reached" in out
    for name in ("steps.jsonl", "summary.json", "trajectory.png"):
        assert (tmp_path / name).stat().st_size > 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "reached" and summary["executed_steps"] == summary["steps"]
    assert summary["assumptions"]["start_region"]["radius_m"] > 0
    assert main(["verify", str(tmp_path / "steps.jsonl")]) == 0
    assert "CERTIFIED (sound mode" in capsys.readouterr().out


def test_run_rejects_a_bad_mode_and_a_bad_scenario(tmp_path, capsys):
    import pytest

    with pytest.raises(SystemExit):
        main(["run", "--mode", "teleport"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"world": {"bounds": [0, 0, 5, 5]}, "start": [0.1, 0.1, 0], "goal": [4, 4]}))
    assert main(["run", str(bad), "--out", str(tmp_path)]) == 2
    assert "start" in capsys.readouterr().err


def test_a_missing_extra_is_named(monkeypatch, capsys):
    import importlib.util

    from rawsafe import _extras

    real = importlib.util.find_spec
    monkeypatch.setattr(_extras.importlib.util, "find_spec", lambda name: None if name == "sympy" else real(name))
    assert main(["prove"]) == 2
    err = capsys.readouterr().err
    assert "rawsafe[proofs]" in err and "sympy" in err


def _default_doc():
    from rawsafe.io import default_scenario_path

    return json.loads(default_scenario_path().read_text())


@pytest.mark.parametrize("name, edit, field", [
    ("string.json", lambda d: d["params"].update(fov_radius="5"), "params.fov_radius"),
    ("boolean.json", lambda d: d.update(goal=[True, 10]), "goal[0]"),
    ("nan.json", lambda d: d.update(start=[2, float("nan"), 0]), "start[1]"),
    ("integer.json", lambda d: d["params"].update(max_steps=12.5), "params.max_steps"),
    ("unknown.json", lambda d: d.update(prams={}), "prams"),
    ("unknown-param.json", lambda d: d["params"].update(fov_raduis=4), "fov_raduis"),
    ("scenario.yaml", lambda d: None, "must end in .json or .toml"),
    ("binary.json", None, "is not UTF-8 text"),
])
def test_bad_scenario_files_exit_2_naming_the_file_and_field(tmp_path, capsys, name, edit, field):
    path = tmp_path / name
    if edit is None:
        path.write_bytes(b"\xff\xfe\x00\x01binary")
    else:
        doc = _default_doc()
        edit(doc)
        path.write_text(json.dumps(doc))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert name in err and field in err and "Traceback" not in err


@pytest.mark.parametrize("name, content, message", [
    ("binary.json", b"\xff\xfe\x00binary", "is not UTF-8 text"),
    ("scene.yaml", b"{}", "must end in .json"),
])
def test_bad_scene_files_exit_2_naming_the_file(tmp_path, capsys, name, content, message):
    path = tmp_path / name
    path.write_bytes(content)
    assert main(["filter", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert name in err and message in err and "Traceback" not in err
