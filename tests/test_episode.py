"""Episode logs: the chain, the mode's argument, what rawsafe verify prints and exits with."""

import copy
import json

import pytest

from property_tests.episode_mutations import reseal as _reseal
from rawsafe.cli import main
from rawsafe.core.episode import verify_episode
from rawsafe.errors import InvalidArgument
from rawsafe.io import default_scenario_path, load_scenario
from rawsafe.planning import PlannerConfig, run_episode


def _log(mode, policy, steps=6):
    sc = load_scenario(default_scenario_path())
    cfg = PlannerConfig.from_scenario(sc, mode, policy)
    records = []
    run_episode(sc.world, sc.start, sc.goal, type(cfg)(**{**cfg.__dict__, "max_steps": steps}), log=records.append)
    return json.loads(json.dumps(records))       # as read back from the file


@pytest.fixture(scope="module")
def sound():
    return _log("sound", "memory")


@pytest.fixture(scope="module")
def paper():
    return _log("paper", "paper")


def test_each_mode_gets_its_verdict(sound, paper):
    v = verify_episode(sound)
    assert v.verdict == "certified" and v.executed == 6 and "start" in v.assumptions[0]
    assert verify_episode(paper).verdict == "conditional" and "H1" in verify_episode(paper).assumptions[0]
    assert verify_episode(_log("awgs", "paper", 3)).verdict == "uncertified"


def test_the_log_is_a_chain_with_a_header_and_a_final_pose(sound):
    assert [r["record"] for r in sound] == ["header"] + ["step"] * 6 + ["final"]
    assert [r["index"] for r in sound] == list(range(8))
    assert all(b["prev"] == a["hash"] for a, b in zip(sound, sound[1:], strict=False))
    assert sound[0]["units"] == {"length": "m", "angle": "rad", "time": "s"}
    step = sound[1]
    assert step["executed"] and step["motions"][0]["start"] == step["pose"]
    assert len(step["ranges"]) == len(sound[0]["sensor"]["ray_angles"])


def test_a_resealed_jump_is_caught_by_continuity(sound):
    bad = copy.deepcopy(sound)
    bad[3]["motions"][0]["start"][0] += 1e-9       # the robot would jump a nanometre
    bad[3]["pose"][0] += 1e-9
    v = verify_episode(_reseal(bad))
    assert v.verdict == "violated" and any("record 3" in p and "robot is at" in p for p in v.problems)


def test_a_motion_outside_the_known_free_cells_is_caught_by_the_replay(sound):
    bad = copy.deepcopy(sound)
    for r in bad[1:-1]:
        r["ranges"] = [0.0] * len(r["ranges"])          # the robot saw nothing: only the start region is known
    v = verify_episode(_reseal(bad))
    assert v.verdict == "violated" and any("motion_in_known_free failed" in p for p in v.problems)


def test_a_sensor_assumption_narrower_than_the_ray_gap_is_refused(sound):
    bad = copy.deepcopy(sound)
    bad[0]["assumptions"]["sensor"]["min_width"] = 0.01
    v = verify_episode(_reseal(bad))
    assert v.verdict == "violated" and "exceed the sensor assumption's width" in v.problems[0]


def test_paper_certificates_must_join_up(paper):
    bad = copy.deepcopy(paper)
    bad[2]["certificates"] = [c for c in bad[2]["certificates"] if c["kind"] != "motion"]
    assert "0 motion certificates" in verify_episode(_reseal(bad)).problems[0]
    bad = copy.deepcopy(paper)
    bad[3]["certificates"] = bad[2]["certificates"]          # step 2's certificates copied into step 3
    assert verify_episode(_reseal(bad)).verdict == "violated"


def test_an_edited_record_breaks_the_chain(sound):
    bad = copy.deepcopy(sound)
    bad[2]["info"]["note"] = "edited"
    assert "hash does not match" in verify_episode(bad).problems[0]
    assert verify_episode(bad[:4] + bad[5:]).verdict == "violated"           # a step deleted


def test_malformed_logs_name_the_record_and_field(sound):
    bad = copy.deepcopy(sound)
    del bad[2]["ranges"]
    with pytest.raises(InvalidArgument, match=r"record 2\.ranges"):
        verify_episode(bad)
    with pytest.raises(InvalidArgument, match="record 6"):
        verify_episode(sound[:-1])                               # cut before the final record


def test_verify_prints_one_verdict_per_episode_and_exits_by_it(tmp_path, sound, paper, capsys):
    both = tmp_path / "two.jsonl"
    both.write_text("".join(json.dumps(r) + "\n" for r in sound + paper))
    assert main(["verify", str(both)]) == 0
    out = capsys.readouterr().out
    assert "episode 0: CERTIFIED" in out and "episode 1: CONDITIONAL" in out
    assert main(["verify", str(both), "--require", "sound"]) == 1
    edited = tmp_path / "edited.jsonl"
    records = copy.deepcopy(sound)
    records[2]["pose"][1] += 0.5
    edited.write_text("".join(json.dumps(r) + "\n" for r in records))
    assert main(["verify", str(edited)]) == 1
    assert "VIOLATED" in capsys.readouterr().out
    cut = tmp_path / "cut.jsonl"
    cut.write_text("".join(json.dumps(r) + "\n" for r in sound[:-1]))
    assert main(["verify", str(cut)]) == 2
