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


def test_a_replayed_or_reused_signed_episode_is_a_violation(keys, tmp_path):
    """Issue 35: the same signed episode twice in one file verified as two; now each signed run names a random
    run id and its recorder's clock under the signature, and a repeat or a reused run id is violated."""
    from rawsafe.core.episode import verify_log

    a, _ = keys
    first, second = _signed_log(a / PRIVATE_KEY_FILE, 3), _signed_log(a / PRIVATE_KEY_FILE, 3)
    head = records(first)[0]
    assert len(head["run_id"]) == 32 and head["recorded_at"].endswith("+00:00")
    assert head["run_id"] != records(second)[0]["run_id"]
    check, key_id = signature_check(a / PUBLIC_KEY_FILE)
    two = verify_log(b"\n".join(first + second), signature_check=check, key_id=key_id)
    assert [v.verdict for v in two] == ["certified", "certified"]
    copied = verify_log(b"\n".join(first + first), signature_check=check, key_id=key_id)
    assert copied[0].verdict == "certified" and copied[1].verdict == "violated"
    assert "repeats episode 0" in copied[1].problems[0] and not copied[1].signatures_checked
    # a second run that claims the first one's id (re-signed by the key holder) is caught by the id
    recs = records(second)
    recs[0]["run_id"] = head["run_id"]
    signer = Signer.from_file(a / PRIVATE_KEY_FILE)
    resealed = reseal(recs)
    from rawsafe.core.episode import SIGNATURE_CONTEXT

    for k, r in enumerate(resealed):
        if r["record"] == "signature":
            r["signature"] = signer.sign(SIGNATURE_CONTEXT + resealed[k - 1]["hash"].encode()).hex()
    resealed = reseal(resealed)
    reused = verify_log(b"\n".join(first + as_lines(resealed)), signature_check=check, key_id=key_id)
    assert reused[1].verdict == "violated" and "reuses the run id" in reused[1].problems[0]


def test_require_signed_fails_unless_every_signature_was_checked(keys, tmp_path, capsys):
    a, _ = keys
    signed = tmp_path / "signed.jsonl"
    signed.write_bytes(b"".join(line + b"\n" for line in _signed_log(a / PRIVATE_KEY_FILE, 3)))
    sc = load_scenario(default_scenario_path())
    cfg = PlannerConfig.from_scenario(sc, "sound", "memory")
    lines: list[bytes] = []
    run_episode(sc.world, sc.start, sc.goal, type(cfg)(**{**cfg.__dict__, "max_steps": 3}), log=lines.append)
    unsigned = tmp_path / "unsigned.jsonl"
    unsigned.write_bytes(b"".join(line + b"\n" for line in lines))
    key = str(a / PUBLIC_KEY_FILE)
    assert main(["verify", str(signed), "--require", "signed"]) == 1               # signed, not checked
    assert "signatures NOT checked" in capsys.readouterr().out.splitlines()[0]
    assert main(["verify", str(signed), "--require", "signed", "--key", key]) == 0
    assert "every signature checked" in capsys.readouterr().out.splitlines()[0]
    assert main(["verify", str(signed), "--require", "signed", "--require", "sound", "--key", key]) == 0
    assert main(["verify", str(unsigned), "--require", "signed"]) == 1
    assert "unsigned" in capsys.readouterr().out
    assert main(["verify", str(unsigned), "--require", "sound"]) == 0
