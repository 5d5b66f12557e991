"""Mutations of real episode logs, for prop_episode_mutations.py and episode_mutation_campaign.py.

A log is handled as its records (``records(lines)``: plain JSON values; every double was written as its
exact decimal, so it reads back bit for bit) and written back as lines (``as_lines``).  *Raw* mutations
leave each record's recorded hash as it was (a log edited, cut or spliced after it was written): every
one must be rejected.  *Resealed* mutations also recompute every index, ``prev`` and ``hash`` (someone
rewrote the chain, as anyone without a signing key can): the ones in ``HARMFUL`` change what the log
claims about the robot's motion, its argument or its outcome, and must be rejected by the checks
themselves (continuity, the known-free replay, the contradiction check, the outcome, the certificates),
not by the hashes.  ``BYTE_KINDS`` mutate the bytes of a resealed log (duplicate keys, inexact numbers,
a missing header, a header asking for too much memory): each must be malformed (exit 2).
``HONEST_ENCODINGS`` re-encode a correct log in ways the format allows (a byte-order mark, CRLF line ends,
a raw U+2028 in a string, a zero written as the integer -0, a number with an exponent): each must still verify.
``FILE_KINDS`` build a file around a correct log (the same episode twice): the copy must be rejected.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re

from rawsafe.core import strict_json
from rawsafe.core.certificate import exact_decimal
from rawsafe.core.episode import encode_record, split_lines, verify_episode
from rawsafe.errors import InvalidArgument

#: every kind, applied raw
KINDS = ("delete", "duplicate", "reorder", "splice", "truncate", "edit_pose", "edit_motion", "edit_final_pose",
         "edit_range", "null_range", "edit_ray_angle", "edit_ellipse", "edit_sensor_assumption",
         "edit_start_region", "drop_known_free", "drop_certificate", "edit_info", "change_mode")
#: kinds that must be rejected even with the chain resealed
HARMFUL = ("delete", "duplicate", "reorder", "splice", "edit_pose", "edit_motion", "edit_final_pose",
           "narrow_sensor", "drop_known_free", "drop_certificate", "edit_ellipse", "change_mode",
           "blank_later_scan", "grow_start_region", "fake_reached")
#: kinds for a log certified on odometry drift, rejected with the chain resealed (a small edit of a pose is
#: within the drift such a log allows, so the kinds above do not all apply to it)
DRIFT_HARMFUL = ("lower_odometer", "drift_jump", "delete", "duplicate", "reorder", "blank_later_scan")
#: byte-level attacks on a resealed log: each must be malformed
BYTE_KINDS = ("duplicate_key", "inexact_number", "headless", "junk_before_header", "nan", "non_ascii_digit",
              "tiny_cell", "huge_extent", "whitespace")
#: re-encodings of a correct log that must still verify
HONEST_ENCODINGS = ("bom", "crlf", "u2028", "minus_zero", "exponent")
#: files of two episodes, the second a copy of the first: the copy must be rejected
FILE_KINDS = ("replayed_episode",)


def records(lines: list[bytes]) -> list[dict]:
    """The records of a log's lines as plain JSON values (doubles read back exactly)."""
    return [json.loads(line) for line in lines]


def as_lines(recs: list[dict]) -> list[bytes]:
    """The records as lines, each with its *recorded* hash (a record edited after it was sealed keeps a stale
    one)."""
    out = []
    for r in recs:
        body = strict_json.encode({k: v for k, v in r.items() if k != "hash"}).encode()
        out.append(body[:-1] + b',"hash":"' + str(r.get("hash", "")).encode() + b'"}')
    return out


def reseal(recs: list[dict]) -> list[dict]:
    """Recompute every index, prev and hash, as a writer would have."""
    prev = None
    for k, r in enumerate(recs):
        r["index"], r["prev"] = k, prev
        r["hash"] = encode_record(r)[-66:-2].decode()
        prev = r["hash"]
    return recs


def _steps(records: list[dict], executed: bool | None = None) -> list[int]:
    return [k for k, r in enumerate(records) if r.get("record") == "step"
            and (executed is None or r.get("executed") == executed)]


def _nudge(x: float, how: float) -> float:
    return x + how * max(abs(x), 1.0)


def mutate(log: list[dict], other: list[dict], kind: str, pick: int, how: float) -> list[dict] | None:
    """``log`` with one mutation of ``kind`` at the ``pick``-th candidate place (modulo their number),
    ``how`` the relative size of a numeric edit; None when the log has no place for it."""
    out = copy.deepcopy(log)
    steps, executed = _steps(out), _steps(out, True)
    mode = out[0]["mode"]

    def at(seq: list[int]) -> int | None:
        return seq[pick % len(seq)] if seq else None

    if kind == "delete":
        k = at(executed)
        if k is None:
            return None
        del out[k]
    elif kind == "duplicate":
        k = at(executed)
        if k is None:
            return None
        out.insert(k, copy.deepcopy(out[k]))
    elif kind == "reorder":
        pairs = [k for k in executed if k + 1 in executed]
        k = at(pairs)
        if k is None:
            return None
        out[k], out[k + 1] = out[k + 1], out[k]
    elif kind == "splice":
        k = at(executed)
        theirs = [r for r in other if r.get("record") == "step" and r.get("executed")]
        if k is None or not theirs:
            return None
        out[k] = copy.deepcopy(theirs[pick % len(theirs)])
    elif kind == "truncate":
        out = out[:1 + pick % (len(out) - 1)]
    elif kind in ("edit_pose", "edit_motion"):
        k = at(executed)
        if k is None:
            return None
        target = out[k]["pose"] if kind == "edit_pose" else out[k]["motions"][pick % len(out[k]["motions"])]["start"]
        target[pick % 2] = _nudge(target[pick % 2], how)
    elif kind == "edit_final_pose":      # a heading edit past the stated heading tolerance (1e-12 rad)
        how = math.copysign(max(abs(how), 1e-9), how) if pick % 3 == 2 else how
        out[-1]["pose"][pick % 3] = _nudge(out[-1]["pose"][pick % 3], how)
    elif kind in ("edit_range", "null_range"):
        k = at(steps)
        if mode != "sound" or k is None:
            return None
        ranges = out[k]["ranges"]
        j = pick % len(ranges)
        if kind == "null_range":
            ranges[j] = 0.0 if ranges[j] is None else None
        else:
            ranges[j] = 1.0 if ranges[j] is None else _nudge(ranges[j], how)
    elif kind == "edit_ray_angle":
        if mode != "sound":
            return None
        angles = out[0]["sensor"]["ray_angles"]
        angles[pick % len(angles)] = _nudge(angles[pick % len(angles)], how * 1e-3)
    elif kind == "edit_ellipse":
        k = at([k for k in executed if out[k]["certificates"]])
        if k is None:
            return None
        cert = out[k]["certificates"][0]      # the step certificate
        key = ("r",) if pick % 2 else ("P", 0, 0)
        node = cert["ellipse"]
        for part in key[:-1]:
            node = node[part]
        node[key[-1]] = exact_decimal(_nudge(float(node[key[-1]]), how))     # well-formed: still a double
    elif kind in ("edit_sensor_assumption", "narrow_sensor"):
        if mode != "sound":
            return None
        sensor = out[0]["assumptions"]["sensor"]
        if kind == "narrow_sensor":      # narrower than the gap between the rays: the argument no longer holds
            sensor["min_width"] = sensor["min_width"] / 10
        else:
            key = "min_width" if pick % 2 else "min_corner_angle"
            sensor[key] = _nudge(sensor[key], how * 1e-3)
    elif kind == "edit_start_region":
        if mode != "sound":
            return None
        region = out[0]["assumptions"]["start_region"]
        if pick % 2:
            region["radius"] = _nudge(region["radius"], how)
        else:
            region["centre"][pick % 2] = _nudge(region["centre"][pick % 2], how)
    elif kind == "drop_known_free":
        k = at(steps)
        if mode != "sound" or k is None:
            return None
        del out[k]["ranges"]
    elif kind == "drop_certificate":
        k = at([k for k in executed if out[k]["certificates"]])
        if k is None:
            return None
        del out[k]["certificates"][pick % len(out[k]["certificates"])]
    elif kind == "edit_info":
        k = at(steps)
        if k is None:
            return None
        out[k]["info"]["note"] = out[k]["info"].get("note", "") + " edited"
    elif kind == "change_mode":
        out[0]["mode"] = {"sound": "paper", "paper": "sound", "awgs": "sound"}[mode]
    elif kind == "blank_later_scan":     # a later scan rewritten to "nothing within range" after earlier returns
        if mode != "sound":
            return None
        later = [k for k in steps if _seen_again(out, k, [j for j in steps if j < k])]
        k = at(later)
        if k is None:
            return None
        out[k]["ranges"] = [None] * len(out[k]["ranges"])
    elif kind == "grow_start_region":    # the assumed start disc grown over returns the first scan recorded
        if mode != "sound" or not steps or not _returns(out[steps[0]]):
            return None
        nearest = min(_returns(out[steps[0]]))
        out[0]["assumptions"]["start_region"]["radius"] = nearest + 0.1 + abs(how)
    elif kind == "fake_reached":         # "reached" though the last pose is far from the goal
        goal, pose = out[0]["goal"], out[-1]["pose"]
        near = math.hypot(goal[0] - pose[0], goal[1] - pose[1]) <= out[0]["goal_tolerance"]
        if out[-1]["status"] == "reached" or near:
            return None
        out[-1]["status"] = "reached"
    elif kind == "lower_odometer":       # an odometry log whose odometer reads less than the travel driven
        k = at([j for j in steps if out[j].get("odometer", 0.0) > 0])
        if k is None:
            return None
        out[k]["odometer"] = out[k]["odometer"] * (0.5 if how > 0 else 0.9)
    elif kind == "drift_jump":           # an odometry step started well beyond the drift the model allows
        k = at([j for j in steps[1:] if "odometer" in out[j]])
        if k is None:
            return None
        out[k]["pose"][0] += 0.5
        for m in out[k]["motions"]:
            m["start"][0] += 0.5
    else:
        raise ValueError(kind)
    return out


def _seen_again(recs: list[dict], k: int, earlier: list[int]) -> bool:
    """Whether a return recorded at an earlier step lies well inside step k's field of view (so that step k's
    scan, blanked, would show its cell free)."""
    sensor = recs[0]["sensor"]
    a0, a1, reach = sensor["ray_angles"][0] + 0.1, sensor["ray_angles"][-1] - 0.1, sensor["max_range"] - 0.5
    x, y, th = recs[k]["pose"]
    for j in earlier:
        px, py, pth = recs[j]["pose"]
        for a, r in zip(sensor["ray_angles"], recs[j]["ranges"], strict=True):
            if r is None or r <= 0:
                continue
            hx, hy = px + r * math.cos(pth + a), py + r * math.sin(pth + a)
            bearing = math.remainder(math.atan2(hy - y, hx - x) - th, 2 * math.pi)
            if math.hypot(hx - x, hy - y) < reach and (sensor["full_circle"] or a0 < bearing < a1):
                return True
    return False


def _returns(step: dict) -> list[float]:
    return [r for r in step.get("ranges", []) if r is not None and r > 0]


def byte_mutation(lines: list[bytes], kind: str, pick: int) -> bytes | None:
    """The file of a correct log's ``lines`` with one byte-level attack (see BYTE_KINDS); None when the log
    has no place for it."""
    original, lines = lines, list(lines)
    k = 1 + pick % (len(lines) - 1)
    at = lines[k].rfind(b'"pose":[') + len(b'"pose":[')       # the record's own pose (keys are sorted)
    end = lines[k].index(b",", at)
    if kind == "duplicate_key":        # a first "pose" that a last-value-wins parser would drop
        lines[k] = lines[k].replace(b'"pose":', b'"pose":[0.0,0.0,0.0],"pose":', 1)
    elif kind == "inexact_number":     # a number that only rounds to a double
        lines[k] = lines[k][:at] + lines[k][at:end] + b"000000000000000000001" + lines[k][end:]
    elif kind == "headless":
        lines = lines[1:]
    elif kind == "junk_before_header":
        lines.insert(0, b'{"record":"note","verdict":"certified"}')
    elif kind == "nan":
        lines[k] = lines[k][:at] + b"NaN" + lines[k][end:]
    elif kind == "non_ascii_digit":    # Arabic-Indic digits, which Decimal() would take
        lines[k] = lines[k][:at] + '"\u0661\u0662"'.encode() + lines[k][end:]
    elif kind in ("tiny_cell", "huge_extent"):
        recs = records(lines)
        if "known_free_grid" not in recs[0]:
            return None
        if kind == "tiny_cell":
            recs[0]["known_free_grid"]["cell"] = 1e-5
        else:
            recs[0]["known_free_grid"]["extent"] = [-1e6, -1e6, 1e6, 1e6]
        lines = as_lines(reseal(recs))
    elif kind == "whitespace":
        lines[k] = lines[k].replace(b'":', b'": ', 1)
    else:
        raise ValueError(kind)
    if lines == list(original):
        return None                       # no place for it in this line
    if kind not in ("headless", "junk_before_header", "tiny_cell", "huge_extent"):
        lines = _reseal_bytes(lines, k)
    return b"".join(line + b"\n" for line in lines)


def _reseal_bytes(lines: list[bytes], k: int) -> list[bytes]:
    """The chain resealed over line k's edited bytes (its hash recomputed on them, every later prev and hash
    with it), as a forger would: only the byte format and the schema can refuse the edit then."""
    out = list(lines)
    body = re.sub(rb',"hash":"[0-9a-f]{64}"\}$', b"}", out[k])
    digest = hashlib.sha256(body).hexdigest()
    out[k] = body[:-1] + b',"hash":"' + digest.encode() + b'"}'
    for j in range(k + 1, len(out)):
        rec = json.loads(out[j])
        rec["prev"] = digest
        out[j] = encode_record(rec)
        digest = out[j][-66:-2].decode()
    return out


def honest_encoding(lines: list[bytes], kind: str) -> bytes:
    """A correct log re-encoded as the format allows (HONEST_ENCODINGS)."""
    if kind == "u2028":
        recs = records(lines)
        recs[-1]["reason"] = recs[-1]["reason"] + "\u2028(line separator inside a string)"
        lines = as_lines(reseal(recs))
    if kind in ("minus_zero", "exponent"):
        from decimal import Decimal

        recs = records(lines)
        head = recs[0]
        if kind == "minus_zero":            # the start heading, or else the goal's first coordinate, written -0
            key, i = ("start", 2) if head["start"][2] == 0 else ("goal", 0)
            head[key][i] = strict_json.Number("-0") if head[key][i] == 0 else head[key][i]
        else:                               # the goal tolerance with an exponent: 0.5 as 5E-1
            head["goal_tolerance"] = strict_json.Number(f"{Decimal(exact_decimal(head['goal_tolerance'])):E}")
        lines = as_lines(reseal(recs))
    data = b"".join(line + (b"\r\n" if kind == "crlf" else b"\n") for line in lines)
    return b"\xef\xbb\xbf" + data if kind == "bom" else data


def file_mutation(lines: list[bytes], kind: str) -> bytes:
    """A file around a correct log (FILE_KINDS)."""
    if kind != "replayed_episode":
        raise ValueError(kind)
    return b"".join(line + b"\n" for line in lines + lines)


def file_outcome(data: bytes) -> str:
    """What ``rawsafe verify`` makes of a file of episodes: "accepted" when every one is certified or
    conditional, "rejected" (exit 1), "malformed" (exit 2) or "crashed"."""
    from rawsafe.core.episode import verify_log

    try:
        verdicts = verify_log(data)
    except InvalidArgument:
        return "malformed"
    except Exception:  # noqa: BLE001 - anything else is a crash, which the campaign counts
        return "crashed"
    return "accepted" if all(v.verdict in ("certified", "conditional") for v in verdicts) else "rejected"


def outcome(log: list[dict] | bytes) -> str:
    """What ``rawsafe verify`` would make of a log (its records, or a file's bytes): "accepted" (certified
    or conditional), "flagged" (certified up to a step where the verdict says the world contradicted the map:
    the evidence there is named, and nothing after it was driven), "rejected" (violated or uncertified: exit 1)
    or "malformed" (exit 2)."""
    try:
        lines = split_lines(log) if isinstance(log, bytes) else as_lines(log)
        v = verify_episode(lines)
    except InvalidArgument:
        return "malformed"
    except Exception:  # noqa: BLE001 - anything else is a crash, which the campaign counts
        return "crashed"
    if v.verdict in ("certified", "conditional"):
        return "flagged" if v.world_changes else "accepted"
    return "rejected"


def is_noop(a: list[dict], b: list[dict]) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)

