"""Signed episode logs: a signature proves who recorded the log and that nothing was changed or cut since."""

import copy

import pytest

from property_tests.episode_mutations import as_lines, records, reseal
from rawsafe.cli import main
from rawsafe.core.episode import verify_episode
from rawsafe.errors import InvalidArgument
from rawsafe.io import default_scenario_path, load_scenario
from rawsafe.planning import PlannerConfig, run_episode
from rawsafe.signing import PRIVATE_KEY_FILE, PUBLIC_KEY_FILE, Signer, generate_key_pair, signature_check


@pytest.fixture(scope="module")
def keys(tmp_path_factory):
    a, b = tmp_path_factory.mktemp("a"), tmp_path_factory.mktemp("b")
    generate_key_pair(a)
    generate_key_pair(b)
    return a, b


def _signed_log(private, steps=12):      # a checkpoint every 10 steps, and one after the final record
    sc = load_scenario(default_scenario_path())
    cfg = PlannerConfig.from_scenario(sc, "sound", "memory")
    lines = []
    run_episode(sc.world, sc.start, sc.goal, type(cfg)(**{**cfg.__dict__, "max_steps": steps}), log=lines.append,
                signer=Signer.from_file(private))
    return lines


def test_a_signed_log_verifies_with_its_key_only(keys):
    a, b = keys
    lines = _signed_log(a / PRIVATE_KEY_FILE)
    kinds = [r["record"] for r in records(lines)]
    assert kinds[-2:] == ["final", "signature"] and kinds.count("signature") >= 2      # checkpoints and the end
    check, key_id = signature_check(a / PUBLIC_KEY_FILE)
    v = verify_episode(lines, signature_check=check, key_id=key_id)
    assert v.verdict == "certified" and v.signed_by == key_id and v.signatures_checked
    assert "every signature checked" in str(v)
    other, other_id = signature_check(b / PUBLIC_KEY_FILE)
    v = verify_episode(lines, signature_check=other, key_id=other_id)
    assert v.verdict == "violated" and "not by the key given" in v.problems[0]
    assert "NOT checked" in str(verify_episode(lines))                 # no key given: said, not hidden


def test_resealing_truncating_or_stripping_a_signed_log_is_detected(keys):
    a, _ = keys
    lines = _signed_log(a / PRIVATE_KEY_FILE)
    check, key_id = signature_check(a / PUBLIC_KEY_FILE)
    forged = records(lines)
    for r in forged:
        if r["record"] == "step":
            r["ranges"] = [None] * len(r["ranges"])          # every scan "nothing within range", resealed
    v = verify_episode(as_lines(reseal(forged)), signature_check=check, key_id=key_id)
    assert v.verdict == "violated" and any("signature does not verify" in p for p in v.problems)
    with pytest.raises(InvalidArgument, match="signature of the final record"):
        verify_episode(lines[:-1], signature_check=check, key_id=key_id)       # the last signature cut off
    cut = records(lines)
    k = max(i for i, r in enumerate(cut) if r["record"] == "step")
    with pytest.raises(InvalidArgument):
        verify_episode(as_lines(cut[:k]), signature_check=check, key_id=key_id)   # cut after a checkpoint
    stripped = [r for r in copy.deepcopy(records(lines)) if r["record"] != "signature"]
    stripped[0]["signing_key"] = None
    v = verify_episode(as_lines(reseal(stripped)), signature_check=check, key_id=key_id)
    assert v.verdict == "violated" and "not signed" in v.problems[0]


def test_keygen_run_sign_and_verify_key_from_the_command_line(tmp_path, keys, capsys):
    assert main(["keygen", "--out", str(tmp_path / "k")]) == 0
    private, public = tmp_path / "k" / PRIVATE_KEY_FILE, tmp_path / "k" / PUBLIC_KEY_FILE
    assert oct(private.stat().st_mode & 0o777) == "0o600"
    assert main(["keygen", "--out", str(tmp_path / "k")]) == 2           # never overwrites a key
    scenario = tmp_path / "s.json"
    scenario.write_text('{"world": {"bounds": [0, 0, 12, 8], "obstacles": []}, "start": [2, 4, 0], '
                        '"goal": [5, 4]}')
    assert main(["run", str(scenario), "--quiet", "--out", str(tmp_path / "o"), "--sign", str(private)]) == 0
    log = str(tmp_path / "o" / "steps.jsonl")
    capsys.readouterr()
    assert main(["verify", log, "--key", str(public), "--require", "sound"]) == 0
    assert "every signature checked" in capsys.readouterr().out
    assert main(["verify", log, "--key", str(keys[1] / PUBLIC_KEY_FILE)]) == 1
    assert main(["verify", log, "--key", str(tmp_path / "missing.pem")]) == 2
