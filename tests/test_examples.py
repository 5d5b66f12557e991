import runpy
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_monitor_example_runs(capsys):
    runpy.run_path(str(EXAMPLES / "monitor_in_another_planner.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "step: SAFE" in out and "may drive" in out


def test_example_scene_file_solves(tmp_path):
    from rawsafe.cli import main

    assert main(["filter", str(EXAMPLES / "wall_with_gap.json"), "--out", str(tmp_path)]) == 0
