"""Mutations of real episode logs, for prop_episode_mutations.py and episode_mutation_campaign.py.

Each mutation edits a copy of a log.  *Raw* mutations leave the hash chain as it was (a log edited,
cut or spliced after it was written): every one must be rejected.  *Resealed* mutations also recompute
every index, ``prev`` and ``hash`` (someone rewrote the chain): the ones in ``HARMFUL`` change what the
log claims about the robot's motion or its argument, and must be rejected by the checks themselves
(continuity, the known-free replay, the certificates), not by the hashes.
"""

from __future__ import annotations

import copy
import json

from rawsafe.core.certificate import exact_decimal
from rawsafe.core.episode import record_hash, verify_episode
from rawsafe.errors import InvalidArgument

#: every kind, applied raw
KINDS = ("delete", "duplicate", "reorder", "splice", "truncate", "edit_pose", "edit_motion", "edit_final_pose",
         "edit_range", "null_range", "edit_ray_angle", "edit_ellipse", "edit_sensor_assumption",
         "edit_start_region", "drop_known_free", "drop_certificate", "edit_info", "change_mode")
#: kinds that must be rejected even with the chain resealed
HARMFUL = ("delete", "duplicate", "reorder", "splice", "edit_pose", "edit_motion", "edit_final_pose",
           "narrow_sensor", "drop_known_free", "drop_certificate", "edit_ellipse", "change_mode")


def reseal(records: list[dict]) -> list[dict]:
    """Recompute every index, prev and hash, as a writer would have."""
    prev = None
    for k, r in enumerate(records):
        r["index"], r["prev"] = k, prev
        r["hash"] = record_hash(r)
        prev = r["hash"]
    return records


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
    elif kind == "edit_final_pose":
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
    else:
        raise ValueError(kind)
    return out


def outcome(records: list[dict]) -> str:
    """What ``rawsafe verify`` would make of a log: "accepted" (certified or conditional), "rejected"
    (violated or uncertified: exit 1) or "malformed" (exit 2)."""
    try:
        v = verify_episode(json.loads(json.dumps(records)))
    except InvalidArgument:
        return "malformed"
    except (TypeError, ValueError, KeyError, IndexError):
        return "crashed"
    return "accepted" if v.verdict in ("certified", "conditional") else "rejected"


def is_noop(a: list[dict], b: list[dict]) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)

