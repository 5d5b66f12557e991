"""Episode logs: the records of one episode as a hash-linked chain, verified as a whole.

Format ``rawsafe-episode``, version 1: JSON lines, one record each; lengths in metres, angles in
radians, times in seconds.  Every record has ``record`` (its kind), ``index`` (0, 1, 2, ...), ``prev``
(the previous record's ``hash``; null in the header) and ``hash``, the SHA-256 of its canonical form
without ``hash`` (:func:`canonical`).

* **header**: ``format``, ``version``, ``mode`` ("sound" | "paper" | "awgs"), ``policy`` (a name),
  ``units``, ``footprint`` [[x, y], ...], ``start`` [x, y, theta], ``goal`` [x, y]; in sound mode also
  ``assumptions`` {``start_region`` {``centre`` [x, y], ``radius``}, ``sensor`` {``min_corner_angle``,
  ``min_width``}}, ``sensor`` {``ray_angles`` [...], ``max_range``, ``full_circle``} and
  ``known_free_grid`` {``extent`` [x0, y0, x1, y1], ``cell``}.
* **step**: ``pose`` [x, y, theta] (where the cycle starts), ``executed`` (whether a motion was driven),
  ``motions`` (the executed motions, empty when not executed), ``ranges`` (sound mode: the scan from
  ``pose`` as the known-free map read it, one range per ray, null for nothing within ``max_range``; 0
  for a ray that showed nothing, all 0 for a scan the planner refused), ``certificates`` (paper mode:
  the step, transition and motion certificates of rawsafe.core.certificate) and ``info`` (anything:
  recorded, never verified).
* **final**: ``pose`` (after the last executed motion), ``status``, ``reason`` and ``info`` (recorded).

:func:`verify_episode` decides, from the records alone:

1. the chain: header first, final last, steps between, indices consecutive, every ``prev`` the previous
   record's hash and every ``hash`` the record's own;
2. continuity: each step starts where the robot is, each executed motion exactly where the one before
   it ended (positions exactly, headings modulo 2 pi), the final pose where the last one ended;
3. the mode's argument.  **sound**: the known-free map is rebuilt from the stated start region and every
   recorded scan, in order, by the trusted :class:`~rawsafe.core.known_free.KnownFree` (which refuses
   rays farther apart than the sensor assumption's width), and every executed motion's swept body must
   lie in it (``motion_in_known_free``) -- certified under the stated assumptions.  **paper**: every
   executed step has a valid step certificate at its pose, a valid motion certificate of exactly its
   motions in the same ellipse and, after the first, a valid transition certificate from the ellipse
   recorded in the previous executed step -- conditional on H1 (every obstacle inside each ellipse was
   sensed).  **awgs**: nothing to certify.

A step that was not executed is not a violation, whatever its certificates say.  numpy and the
standard library only.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from .certificate import verify_certificate
from .footprint import Footprint, Pose
from .known_free import KnownFree, SensorAssumption
from .schema import array, ellipse_field, json_object, motion_field, number, one_of, pose_field, show, typed

FORMAT = "rawsafe-episode"
VERSION = 1
MODES = ("sound", "paper", "awgs")
UNITS = {"length": "m", "angle": "rad", "time": "s"}
#: problems reported per episode before the rest are counted only
MAX_PROBLEMS = 20
_LINK = {"record", "index", "prev", "hash"}


def canonical(record: dict) -> bytes:
    """The canonical form of a record: JSON with sorted keys, no spaces, ASCII, without its ``hash`` field;
    floats as Python writes them (the shortest decimal that reads back as the same double)."""
    body = {k: v for k, v in record.items() if k != "hash"}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False).encode()


def record_hash(record: dict) -> str:
    """SHA-256 (hex) of the record's canonical form."""
    return hashlib.sha256(canonical(record)).hexdigest()


@dataclass(frozen=True)
class EpisodeVerdict:
    """What an episode log certifies.

    ``verdict``: "certified" (sound argument, under ``assumptions``), "conditional" (paper argument: holds
    only if H1 does), "uncertified" (AWGS: nothing to certify) or "violated" (``problems`` name the record
    and the check).  ``steps`` counts the step records, ``executed`` the executed ones.
    """

    verdict: str
    mode: str
    assumptions: tuple[str, ...]
    steps: int
    executed: int
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return self.verdict != "violated"

    def __str__(self) -> str:
        head = f"{self.verdict.upper()} ({self.mode} mode, {self.steps} steps, {self.executed} executed)"
        if self.problems:
            return head + "\n" + "\n".join(f"  {p}" for p in self.problems)
        return head + "".join(f"\n  assumes: {a}" for a in self.assumptions)


def verify_episode(records: Sequence[Any]) -> EpisodeVerdict:
    """Verify one episode log (its records in file order) as a whole; see the module docstring.

    Raises
    ------
    InvalidArgument
        A record is malformed (not the schema); the message names the record and the field.
    """
    if not isinstance(records, (list, tuple)) or len(records) < 2:
        raise InvalidArgument("episode", "must be a header, steps and a final record")
    header = _header(records[0])
    mode = header["mode"]
    fp = header["footprint"]
    steps = [_step(r, f"record {k}", mode, header) for k, r in enumerate(records[1:-1], start=1)]
    final = _final(records[-1], f"record {len(records) - 1}")
    problems = _chain_problems(records)
    here = header["start"]
    for k, s in enumerate(steps, start=1):
        if not _same_pose(s["pose"], here):
            problems.append(f"record {k}: the step starts at {_tuple(s['pose'])}, the robot is at {_tuple(here)}")
        for i, m in enumerate(s["motions"]):
            if not _same_pose(m.start, here):
                problems.append(f"record {k}: motion {i} starts at {_tuple(m.start)}, the robot is at {_tuple(here)}")
            here = m.end
    if not _same_pose(final["pose"], here):
        problems.append(f"record {len(records) - 1}: the final pose {_tuple(final['pose'])} is not where the last "
                        f"motion ended, {_tuple(here)}")
    assumptions: tuple[str, ...] = ()
    if not problems:        # a broken chain certifies nothing: the argument is replayed only on a whole one
        argument, assumptions = _argument(mode, header, steps, fp)
        problems += argument
    executed = sum(s["executed"] for s in steps)
    if problems:
        verdict = "violated"
    else:
        verdict = {"sound": "certified", "paper": "conditional", "awgs": "uncertified"}[mode]
    if len(problems) > MAX_PROBLEMS:
        problems = problems[:MAX_PROBLEMS] + [f"... and {len(problems) - MAX_PROBLEMS} more"]
    return EpisodeVerdict(verdict, mode, assumptions, len(steps), executed, tuple(problems))


# ----------------------------------------------------------------------------- records
def _header(r: Any) -> dict:
    base = _LINK | {"format", "version", "mode", "policy", "units", "footprint", "start", "goal"}
    sound = {"assumptions", "sensor", "known_free_grid"}
    if not isinstance(r, dict) or r.get("format") != FORMAT:
        raise InvalidArgument("record 0", f"must be a {FORMAT} header, got {show(r)}")
    mode = one_of(r.get("mode"), "record 0.mode", MODES)
    d = json_object(r, "record 0", base | (sound if mode == "sound" else set()))
    one_of(d["record"], "record 0.record", ("header",))
    if typed(d["version"], "record 0.version", int) != VERSION:
        raise InvalidArgument("record 0.version", f"must be {VERSION}, got {show(d['version'])}")
    if d["units"] != UNITS:
        raise InvalidArgument("record 0.units", f"must be {UNITS}, got {show(d['units'])}")
    typed(d["policy"], "record 0.policy", str)
    try:
        fp = Footprint(array(d["footprint"], "record 0.footprint", (None, 2)))
    except InvalidArgument as exc:
        raise InvalidArgument("record 0.footprint", str(exc).split(": ", 1)[-1]) from None
    out = {"mode": mode, "footprint": fp, "start": pose_field(d["start"], "record 0.start"),
           "goal": array(d["goal"], "record 0.goal", (2,))}
    if mode == "sound":
        a = json_object(d["assumptions"], "record 0.assumptions", {"start_region", "sensor"})
        reg = json_object(a["start_region"], "record 0.assumptions.start_region", {"centre", "radius"})
        sen = json_object(a["sensor"], "record 0.assumptions.sensor", {"min_corner_angle", "min_width"})
        radius = number(reg["radius"], "record 0.assumptions.start_region.radius")
        alpha = number(sen["min_corner_angle"], "record 0.assumptions.sensor.min_corner_angle")
        width = number(sen["min_width"], "record 0.assumptions.sensor.min_width")
        if not (radius >= 0 and 0 < alpha < math.pi and width > 0):
            raise InvalidArgument("record 0.assumptions", "need radius >= 0, 0 < min_corner_angle < pi, min_width > 0")
        s = json_object(d["sensor"], "record 0.sensor", {"ray_angles", "max_range", "full_circle"})
        g = json_object(d["known_free_grid"], "record 0.known_free_grid", {"extent", "cell"})
        out["assumptions"] = {"start_region": {"centre": array(reg["centre"], "record 0.assumptions.start_region"
                                                                              ".centre", (2,)), "radius": radius},
                              "sensor": SensorAssumption(alpha, width)}
        out["sensor"] = {"ray_angles": array(s["ray_angles"], "record 0.sensor.ray_angles", (None,)),
                         "max_range": number(s["max_range"], "record 0.sensor.max_range"),
                         "full_circle": typed(s["full_circle"], "record 0.sensor.full_circle", bool)}
        out["grid"] = {"extent": array(g["extent"], "record 0.known_free_grid.extent", (4,)),
                       "cell": number(g["cell"], "record 0.known_free_grid.cell")}
    return out


def _step(r: Any, field: str, mode: str, header: dict) -> dict:
    keys = _LINK | {"pose", "executed", "motions", "certificates", "info"} | ({"ranges"} if mode == "sound" else set())
    d = json_object(r, field, keys)
    one_of(d["record"], f"{field}.record", ("step",))
    executed = typed(d["executed"], f"{field}.executed", bool)
    raw = d["motions"]
    if not isinstance(raw, list) or bool(raw) != executed:
        raise InvalidArgument(f"{field}.motions", "must list the executed motions (none when not executed), got "
                                                  f"{show(raw)} with executed = {executed}")
    certs = d["certificates"]
    if not isinstance(certs, list):
        raise InvalidArgument(f"{field}.certificates", f"must be a list, got {show(certs)}")
    if not isinstance(d["info"], dict):
        raise InvalidArgument(f"{field}.info", f"must be a JSON object, got {show(d['info'])}")
    out = {"pose": pose_field(d["pose"], f"{field}.pose"), "executed": executed, "certificates": certs,
           "motions": [motion_field(m, f"{field}.motions[{i}]") for i, m in enumerate(raw)], "field": field}
    if mode == "sound":
        n = len(header["sensor"]["ray_angles"])
        ranges = d["ranges"]
        if not isinstance(ranges, list) or len(ranges) != n:
            raise InvalidArgument(f"{field}.ranges", f"must be a list of {n} ranges (null: nothing within range), "
                                                     f"got {show(ranges)}")
        out["ranges"] = np.array([math.inf if v is None else number(v, f"{field}.ranges[{i}]")
                                  for i, v in enumerate(ranges)], dtype=float)
    return out


def _final(r: Any, field: str) -> dict:
    d = json_object(r, field, _LINK | {"pose", "status", "reason", "info"})
    if not isinstance(d["info"], dict):
        raise InvalidArgument(f"{field}.info", f"must be a JSON object, got {show(d['info'])}")
    one_of(d["record"], f"{field}.record", ("final",))
    typed(d["status"], f"{field}.status", str)
    typed(d["reason"], f"{field}.reason", str)
    return {"pose": pose_field(d["pose"], f"{field}.pose")}


# ----------------------------------------------------------------------------- the checks
def _argument(mode: str, header: dict, steps: list[dict], fp: Footprint) -> tuple[list[str], tuple[str, ...]]:
    """The mode's argument on a whole chain: its problems and the assumptions it rests on."""
    if mode == "sound":
        region, sensor = header["assumptions"]["start_region"], header["assumptions"]["sensor"]
        return _sound_problems(header, steps, fp), (
            f"the disc of radius {region['radius']:g} m about ({region['centre'][0]:g}, {region['centre'][1]:g}) "
            "was free at the start",
            f"obstacles are convex pieces with corner angles >= {math.degrees(sensor.min_corner_angle):g} deg, "
            f"each at least {sensor.min_width * 100:g} cm wide (sensor assumption S)")
    if mode == "paper":
        return _paper_problems(steps, fp), ("H1: every obstacle inside each ellipse was sensed (not checked; the "
                                            "paper's argument needs it)",)
    return [], ()


def _chain_problems(records: Sequence[dict]) -> list[str]:
    out = []
    prev = None
    for k, r in enumerate(records):
        if r["index"] != k or isinstance(r["index"], bool):
            out.append(f"record {k}: index {show(r['index'])}, expected {k} (a record is missing, repeated or moved)")
        if r["prev"] != prev:
            out.append(f"record {k}: prev is not the hash of record {k - 1}" if k else "record 0: prev must be null")
        try:
            own = record_hash(r)
        except (TypeError, ValueError):
            raise InvalidArgument(f"record {k}", "cannot be put in canonical form (a non-finite number?)") from None
        if r["hash"] != own:
            out.append(f"record {k}: hash does not match its content (edited after it was written)")
        prev = r["hash"]
    return out


def _sound_problems(header: dict, steps: list[dict], fp: Footprint) -> list[str]:
    grid, sensor, region = header["grid"], header["sensor"], header["assumptions"]["start_region"]
    try:
        known = KnownFree(tuple(grid["extent"]), grid["cell"], header["assumptions"]["sensor"])
    except InvalidArgument as exc:
        raise InvalidArgument(f"record 0.known_free_grid.{exc.field}", str(exc).split(": ", 1)[-1]) from None
    known.add_disc(region["centre"], region["radius"])
    out = []
    for s in steps:
        pose = s["pose"]
        try:
            known.add_scan(pose.position, pose.theta, sensor["ray_angles"], s["ranges"], sensor["max_range"],
                           sensor["full_circle"])
        except InvalidArgument as exc:
            out.append(f"{s['field']}: the scan cannot be added: {exc}")
            return out
        if s["executed"]:
            check = known.motion_clear(fp, s["motions"])
            if not check.passed:
                why = check.detail or f"margin {check.margin:g} m"
                out.append(f"{s['field']}: motion_in_known_free failed ({why})")
    return out


def _paper_problems(steps: list[dict], fp: Footprint) -> list[str]:
    out, previous = [], None
    for s in steps:
        if not s["executed"]:
            continue
        where = s["field"]
        by_kind: dict[str, list] = {}
        for i, c in enumerate(s["certificates"]):
            try:
                v = verify_certificate(c)
            except InvalidArgument as exc:
                raise InvalidArgument(f"{where}.certificates[{i}].{exc.field}", str(exc).split(": ", 1)[-1]) from None
            by_kind.setdefault(v.kind, []).append((c, v))
        step = _one_valid(by_kind, "step", where, out)
        motion = _one_valid(by_kind, "motion", where, out)
        if step is None or motion is None:
            previous = None
            continue
        ellipse = _ellipse_of(step, "ellipse")
        if not (_same_pose(pose_field(step["pose"], "pose"), s["pose"]) and _same_footprint(step, fp)):
            out.append(f"{where}: the step certificate is not of this step's pose and footprint")
        if _ellipse_of(motion, "ellipse") != ellipse:
            out.append(f"{where}: the motion certificate's ellipse is not the step certificate's")
        if [motion_field(m, "motions") for m in motion["motions"]] != s["motions"]:
            out.append(f"{where}: the motion certificate is not of the executed motions")
        if previous is not None:
            transition = _one_valid(by_kind, "transition", where, out)
            if transition is not None and (_ellipse_of(transition, "ellipse") != previous
                                           or _ellipse_of(transition, "next_ellipse") != ellipse
                                           or not _same_pose(pose_field(transition["pose"], "pose"), s["pose"])):
                out.append(f"{where}: the transition certificate does not join the previous step's ellipse to this one")
        previous = ellipse
    return out


def _one_valid(by_kind: dict, kind: str, where: str, out: list[str]) -> dict | None:
    found = by_kind.get(kind, [])
    if len(found) != 1:
        out.append(f"{where}: {len(found)} {kind} certificates, expected one")
        return None
    cert, verdict = found[0]
    if not verdict.valid:
        out.append(f"{where}: the {kind} certificate is not valid: {'; '.join(verdict.problems[:2])}")
        return None
    return cert


def _ellipse_of(cert: dict, key: str) -> tuple:
    e = ellipse_field(cert[key], key)
    return tuple(e.P.ravel().tolist()) + tuple(e.q.tolist()) + (e.r,)


def _same_footprint(cert: dict, fp: Footprint) -> bool:
    got = array(cert["footprint"], "footprint", (None, 2))
    return got.shape == fp.vertices.shape and bool((got == fp.vertices).all())


def _same_pose(a: Pose, b: Pose) -> bool:
    """The same position exactly and the same heading modulo 2 pi."""
    return a.x == b.x and a.y == b.y and math.remainder(a.theta, 2 * math.pi) == math.remainder(b.theta, 2 * math.pi)


def _tuple(p: Pose) -> tuple[float, float, float]:
    return (p.x, p.y, p.theta)

