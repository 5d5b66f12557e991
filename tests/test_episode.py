"""Episode logs: the chain, the mode's argument, what rawsafe verify prints and exits with."""

import copy

import pytest

from property_tests.episode_mutations import as_lines, records
from property_tests.episode_mutations import reseal as _reseal_records
from rawsafe.cli import main
from rawsafe.core.episode import verify_episode as _verify
from rawsafe.errors import InvalidArgument
from rawsafe.io import default_scenario_path, load_scenario
from rawsafe.planning import PlannerConfig, run_episode


def _log(mode, policy, steps=6):
    sc = load_scenario(default_scenario_path())
    cfg = PlannerConfig.from_scenario(sc, mode, policy)
    lines = []
    run_episode(sc.world, sc.start, sc.goal, type(cfg)(**{**cfg.__dict__, "max_steps": steps}), log=lines.append)
    return records(lines)       # as read back from the file


def verify_episode(recs):
    return _verify(as_lines(recs))


def _reseal(recs):
    return _reseal_records(recs)


def _file(recs):
    return b"".join(line + b"\n" for line in as_lines(recs))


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
    both.write_bytes(_file(sound) + _file(paper))
    assert main(["verify", str(both)]) == 0
    out = capsys.readouterr().out
    assert "episode 0: CERTIFIED" in out and "episode 1: CONDITIONAL" in out
    assert main(["verify", str(both), "--require", "sound"]) == 1
    edited = tmp_path / "edited.jsonl"
    recs = copy.deepcopy(sound)
    recs[2]["pose"][1] += 0.5
    edited.write_bytes(_file(recs))
    assert main(["verify", str(edited)]) == 1
    assert "VIOLATED" in capsys.readouterr().out
    cut = tmp_path / "cut.jsonl"
    cut.write_bytes(_file(sound[:-1]))
    assert main(["verify", str(cut)]) == 2


# ----------------------------------------------------------------------------- trust, round three
def test_a_later_scan_blanked_over_an_earlier_return_is_a_contradiction(sound):
    """An earlier scan recorded an obstacle that a later scan, rewritten to "nothing within range", shows free."""
    from property_tests.episode_mutations import mutate

    bad = mutate(sound, sound, "blank_later_scan", 0, 0.0)
    assert bad is not None
    v = verify_episode(_reseal(bad))
    assert v.verdict == "violated" and any("contradictory evidence" in p or "motion_in_known_free" in p
                                           or "drives after the world contradicted the map" in p for p in v.problems)


def test_a_start_region_grown_over_recorded_returns_is_a_contradiction(sound):
    import math

    angles, region = sound[0]["sensor"]["ray_angles"], sound[0]["assumptions"]["start_region"]
    hits = [(x + r * math.cos(t + a), y + r * math.sin(t + a)) for s in sound[1:-1]
            for (x, y, t) in [s["pose"]] for a, r in zip(angles, s["ranges"], strict=True) if r]
    bad = copy.deepcopy(sound)
    bad[0]["assumptions"]["start_region"]["radius"] = min(math.dist(h, region["centre"]) for h in hits) + 0.5
    v = verify_episode(_reseal(bad))
    assert v.verdict == "violated" and any("inside the disc the map started from" in p for p in v.problems), v.problems


def test_the_final_status_is_checked_against_the_goal(sound):
    bad = copy.deepcopy(sound)
    assert bad[-1]["status"] == "step-limit"
    bad[-1]["status"] = "reached"                                   # 6 steps in: far from the goal
    v = verify_episode(_reseal(bad))
    assert v.verdict == "violated" and "from the goal" in v.problems[0]
    bad[-1]["status"] = "collided"
    assert "contradicts" in verify_episode(_reseal(bad)).problems[0]
    bad[-1]["status"] = "teleported"
    with pytest.raises(InvalidArgument, match=r"record 7\.status"):
        verify_episode(_reseal(bad))


def test_a_heading_written_plus_two_pi_still_joins(sound):
    import math

    ok = copy.deepcopy(sound)
    ok[2]["pose"][2] += 2 * math.pi
    ok[-1]["pose"][2] -= 2 * math.pi
    assert verify_episode(_reseal(ok)).verdict == "certified"
    bad = copy.deepcopy(sound)
    bad[2]["pose"][2] += 1e-9                                        # a real turn, however small
    assert verify_episode(_reseal(bad)).verdict == "violated"


def test_the_verdict_states_every_claim_exactly(sound, tmp_path, capsys):
    v = verify_episode(sound)
    claims = dict(v.claims)
    assert claims["footprint (m, body frame)"] == repr(sound[0]["footprint"])
    assert claims["start pose (x m, y m, theta rad)"] == repr(tuple(sound[0]["start"]))
    assert repr(sound[0]["sensor"]["max_range"]) in claims["sensor"] and "241 rays" in claims["sensor"]
    assert repr(sound[0]["known_free_grid"]["cell"]) in claims["known-free grid"]
    assert claims["policy"] == "'memory'" and claims["mode"] == "sound" and claims["steps"] == "6 (6 executed)"
    assert len(v.header_digest) == 64
    path = tmp_path / "log.jsonl"
    path.write_bytes(_file(sound))
    assert main(["verify", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"header sha256: {v.header_digest}" in out and "signature: unsigned" in out and "0.05 m wide" in out


def _exit(tmp_path, data: bytes, *extra) -> int:
    path = tmp_path / "log.jsonl"
    path.write_bytes(data)
    return main(["verify", str(path), *extra])


def test_records_without_their_header_are_never_certificates(tmp_path, paper, sound, capsys):
    body = _file(paper).split(b"\n", 1)[1]
    body = body.rsplit(b"\n", 2)[0] + b"\n"                         # header and final record deleted
    assert _exit(tmp_path, body, "--require", "sound") == 2
    assert "header" in capsys.readouterr().err
    assert _exit(tmp_path, b'{"record":"note","verdict":"certified"}\n' + _file(sound)) == 2    # junk first
    certs = [c for r in paper[1:-1] for c in r["certificates"]]
    import json

    assert _exit(tmp_path, json.dumps(certs).encode()) == 0          # a certificate list is one ...
    assert _exit(tmp_path, json.dumps(certs).encode(), "--require", "sound") == 1    # ... that never is sound


def test_duplicate_keys_unicode_digits_and_nan_are_malformed(tmp_path, sound):
    data = _file(sound)
    assert _exit(tmp_path, data.replace(b'"motions":', b'"motions":[],"motions":', 1)) == 2
    assert _exit(tmp_path, data.replace(b'"status":', b'"status":"collided","status":', 1)) == 2
    line = data.split(b"\n")[3]
    at = line.rfind(b'"pose":[') + 8
    arabic = line[:at] + '"\u0663"'.encode() + line[line.index(b",", at):]
    assert _exit(tmp_path, data.replace(line, arabic)) == 2
    assert _exit(tmp_path, data.replace(b'"goal_tolerance":0.5', b'"goal_tolerance":NaN')) == 2


def test_a_wrong_record_kind_and_greedy_grids_exit_2_quickly(tmp_path, sound, capsys):
    assert _exit(tmp_path, _file(sound).replace(b'"record":"header"', b'"record":"Header"', 1)) == 2
    for cell in (1e-5, 0.002):
        bad = copy.deepcopy(sound)
        bad[0]["known_free_grid"]["cell"] = cell
        assert _exit(tmp_path, _file(_reseal(bad))) == 2
        assert "known_free_grid" in capsys.readouterr().err


def test_honest_encodings_are_accepted(tmp_path, sound):
    data = _file(sound)
    assert _exit(tmp_path, b"\xef\xbb\xbf" + data) == 0
    assert _exit(tmp_path, data.replace(b"\n", b"\r\n")) == 0
    recs = copy.deepcopy(sound)
    recs[-1]["reason"] += "\u2028 and \u2029 inside a string"
    assert _exit(tmp_path, _file(_reseal(recs))) == 0


def test_a_version_1_log_is_refused_by_name(sound):
    old = copy.deepcopy(sound)
    old[0]["version"] = 1
    with pytest.raises(InvalidArgument, match=r"record 0\.version.*version 1"):
        verify_episode(_reseal(old))


def test_each_new_check_is_what_catches_its_forgery(sound, monkeypatch):
    """Mutation probes: without the contradiction checks (the evidence as a whole, each scan's returns against the
    map before it, and the earlier returns in what each scan shows free) the blanked scan verifies, and without
    the heading tolerance an honest heading written as theta + 2 pi is refused."""
    import math

    import rawsafe.core.episode as episode
    from property_tests.episode_mutations import mutate
    from rawsafe.core.known_free import MARGIN_M, KnownFree

    assert 0 < episode.HIT_TOLERANCE_M < MARGIN_M           # honest returns stay MARGIN_M away from known cells
    forged = _reseal(mutate(sound, sound, "blank_later_scan", 0, 0.0))
    assert verify_episode(forged).verdict == "violated"
    with monkeypatch.context() as m:
        m.setattr(episode, "_contradictions", lambda *a: [])
        assert verify_episode(forged).verdict == "violated"
        m.setattr(episode, "_world_change", lambda *a: "")
        assert verify_episode(forged).verdict == "violated"
        m.setattr(KnownFree, "_note_hits", lambda *a: None)
        assert verify_episode(forged).verdict == "certified"
    turned = copy.deepcopy(sound)                 # headings integrated over 50 turns, never wrapped
    turned[2]["pose"][2] += 100 * math.pi
    turned[-1]["pose"][2] += 100 * math.pi
    assert verify_episode(_reseal(turned)).verdict == "certified"
    with monkeypatch.context() as m:
        m.setattr(episode, "HEADING_TOL_RAD", 0.0)
        assert verify_episode(_reseal(turned)).verdict == "violated"


def _spellings(value) -> list[str]:
    """Other texts of exactly the same number: integers as floats and exponents ("-0" for 0), floats with trailing
    zeros, exponents and upper-case E."""
    from decimal import Decimal

    from rawsafe.core.strict_json import exact_text

    if isinstance(value, int):
        out = [f"{value}.0", f"{value}e0", f"{value}E+00", f"{value}.000e-0"]
        return out + (["-0", "-0.0", "-0e0"] if value == 0 else [])
    text = exact_text(value)
    d = Decimal(text)
    sign, digits, exponent = d.as_tuple()
    out = [f"{d:e}", f"{d:E}", f"{'-' if sign else ''}{''.join(map(str, digits))}e{exponent}"]
    if "E" not in text and "e" not in text:
        out += [text + "000", text + "e0", text + "E-0"]
    return out + (["-0", "0.0", "-0.0"] if value == 0 else [])


def _leaves(value, path=()):
    """The paths of a record's numbers (long lists: their first two and last entries)."""
    if isinstance(value, dict):
        for k, v in value.items():
            if k not in ("hash", "prev"):
                yield from _leaves(v, (*path, k))
    elif isinstance(value, list):
        picks = range(len(value)) if len(value) <= 3 else (0, 1, len(value) - 1)
        for i in picks:
            yield from _leaves(value[i], (*path, i))
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path, value


def test_every_exact_spelling_of_every_number_is_accepted(sound):
    """Issue 35: the integer -0 in a header's start heading was refused though it is 0 exactly.  Every number of
    the header, a step and the final record, respelled by every exact spelling the format allows (integer fields
    -- index, version, a motion's gear, steer and turn -- only as integers), still verifies as the same certified
    episode."""
    from rawsafe.core.strict_json import Number

    integers = {"index", "version", "gear", "steer", "turn"}          # the format's integer fields
    failed, tried = [], 0
    for k in (0, 1, len(sound) - 1):
        for path, value in _leaves(sound[k]):
            for text in _spellings(value):
                if path[-1] in integers and not text.lstrip("-").isdigit():
                    continue
                recs = copy.deepcopy(sound)
                node = recs[k]
                for p in path[:-1]:
                    node = node[p]
                node[path[-1]] = Number(text)
                tried += 1
                try:
                    verdict = verify_episode(_reseal(recs)).verdict
                except InvalidArgument as exc:
                    verdict = f"malformed: {exc}"
                if verdict != "certified":
                    failed.append((k, path, text, verdict))
    assert tried > 200 and not failed, failed[:5]
