"""Episode logs: the records of one episode as a hash-linked (and optionally signed) chain of byte lines,
verified as a whole.

**Byte format** ``rawsafe-episode``, version 2.  A log is UTF-8 text (a leading byte-order mark is allowed
and ignored), one record per line, lines ended by ``\n`` (a ``\r`` before it is ignored; a raw U+2028 inside
a string is text, not a line break).  Each line is the record's canonical JSON text
(:mod:`rawsafe.core.strict_json`: sorted keys, no white space, every double as its exact decimal) followed by
its hash: ``{...,"hash":"<64 hex digits>"}``, where the hash is the SHA-256 of the line's own bytes with the
``,"hash":"…"`` member removed -- the bytes, not a re-encoding of what a parser made of them.  A line that
is not canonical (other white space or key order, a duplicate key, a number that is not exactly a double,
NaN) is malformed.  Lengths in metres, angles in radians, times in seconds.

Every record has ``record`` (its kind), ``index`` (0, 1, 2, ...), ``prev`` (the previous record's hash;
null in the header) and ``hash``.

* **header** (line 1 of an episode): ``format``, ``version``, ``mode`` ("sound" | "paper" | "awgs"),
  ``policy`` (a name), ``units``, ``footprint`` ([[x, y], ...], a convex polygon, or {``radius``}, a disc
  about the reference point), ``start`` [x, y, theta], ``goal`` [x, y],
  ``goal_tolerance`` (m), ``signing_key`` (the key id of a signed log, else null), optionally ``run_id`` (32
  hex digits, random per run) and ``recorded_at`` (the recorder's clock; both in every signed log rawsafe writes,
  under the signature: a copy of an episode is then told from a second run); in sound mode also
  ``assumptions`` {``start_region`` {``centre`` [x, y], ``radius``}, ``sensor`` {``min_corner_angle``,
  ``min_width``}, optionally ``world`` [text, ...] (what the world the episode ran in is assumed to lack: at
  most MAX_WORLD_ITEMS lines, each at most MAX_WORLD_TEXT characters; stated with the verdict, not checked)},
  ``sensor`` {``ray_angles`` [...] (rad about the heading), ``max_range`` (the range the
  map trusts), ``full_circle``, ``offset`` [x, y] (the sensor's position in the body frame)},
  ``known_free_grid`` {``extent`` [x0, y0, x1, y1], ``cell``, and under odometry bounds or an obstacle speed
  ``bands``} and optionally ``bounds`` (rawsafe.core.bounds; with ``odometry``: every step records its
  ``odometer``; with ``obstacle_speed``: every step and the final record their ``time``).
* **step**: ``pose`` [x, y, theta] (where the cycle starts), ``executed`` (whether a motion was driven),
  ``motions`` (the executed motions, empty when not executed), ``ranges`` (sound mode: the scan from
  ``pose`` as the known-free map read it, one range per ray, null for nothing within ``max_range``; 0
  for a ray that showed nothing, all 0 for a scan the planner refused), ``certificates`` (paper mode:
  the step, transition and motion certificates of rawsafe.core.certificate) and ``info`` (anything:
  recorded, never verified); optionally ``time`` (s, when its scan was taken; never decreasing) and ``restart``
  {``centre``, ``radius``} (the map rebuilt from this step's scan and that disc, assumed free, after a scan
  contradicted it).
* **final**: ``pose`` (after the last executed motion), ``status`` (one of :data:`STATUSES`), ``reason``
  and ``info`` (recorded), optionally ``time``.
* **signature** (signed logs): ``key_id`` and ``signature``, the hex Ed25519 signature of
  :data:`SIGNATURE_CONTEXT` followed by ``prev`` (the hash of the record before it, which chains every
  record before).  A signed log has one after the final record and may have checkpoints after steps.
  The signature itself is checked outside the trusted core (``rawsafe.signing``, the ``sign`` extra),
  through the ``signature_check`` callback of :func:`verify_episode`.

:func:`verify_episode` decides, from the lines alone:

1. the chain: header first, final last (then its signature, if signed), steps between, indices
   consecutive, every ``prev`` the previous record's hash and every ``hash`` the hash of its line's bytes;
2. continuity: each step starts where the robot is, each executed motion where the one before it ended
   (positions exactly, headings modulo 2 pi within :func:`heading_tolerance`), the final pose where the
   last one ended;
3. the outcome: a final status "reached" needs the final pose within ``goal_tolerance`` of the goal; a
   final status "collided" contradicts any argument the log makes (sound or paper);
4. the mode's argument.  **sound**: the known-free map is rebuilt from the stated start region and every
   recorded scan, in order, by the trusted :class:`~rawsafe.core.known_free.KnownFree` (which refuses
   rays farther apart than the sensor assumption's width), and every executed motion's swept body must
   lie in it (``motion_in_known_free``; with an obstacle speed, as the map stands when the robot is at rest:
   rawsafe.core.moving); and the evidence must not contradict itself: no recorded return (a range in (0,
   max_range]) may lie inside the stated start region or in a cell any scan showed free (by more than
   HIT_TOLERANCE_M) -- certified under the stated assumptions.  A scan that contradicts the map built before it
   (KnownFree.world_change; in a static world also KnownFree.vacated) is where the world changed: the episode is
   certified up to it (the verdict's ``world_changes`` says where and why), and a motion after it is a
   violation unless a later ``restart`` rebuilt the map.  **paper**: every executed
   step has a valid step certificate at its pose, a valid motion certificate of exactly its motions in
   the same ellipse and, after the first, a valid transition certificate from the ellipse recorded in the
   previous executed step -- conditional on H1 (every obstacle inside each ellipse was sensed).
   **awgs**: nothing to certify.

A step that was not executed is not a violation, whatever its certificates say.  The header may not ask
for more than MAX_GRID_CELLS cells, MAX_SCAN_BOX_CELLS cells in one scan's box or MAX_RAYS rays (about
0.6 GiB of working memory at most); a larger one is malformed.  numpy and the standard library only.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidArgument
from . import strict_json
from .bounds import BOUND_FIELDS, EXACT, ErrorBounds
from .certificate import verify_certificate
from .drift import DRIFT_FIELDS, OdometryDrift, check_bands
from .footprint import Disc, Footprint, Pose
from .known_free import HIT_TOLERANCE_M, KnownFree, SensorAssumption, scan_returns
from .motion_check import POSE_ROUNDING_M
from .schema import array, ellipse_field, json_object, motion_field, number, one_of, pose_field, show, typed

FORMAT = "rawsafe-episode"
VERSION = 2
MODES = ("sound", "paper", "awgs")
KINDS = ("header", "step", "final", "signature")
STATUSES = ("reached", "stopped-safe", "step-limit", "oscillation", "collided")
UNITS = {"length": "m", "angle": "rad", "time": "s"}
#: the bytes a signature record signs come after this
SIGNATURE_CONTEXT = b"rawsafe-episode-v2 chain head "
#: problems reported per episode before the rest are counted only
MAX_PROBLEMS = 20
#: what a header may ask the verifier to build (memory: a bool per cell, ~300 bytes per box cell)
MAX_GRID_CELLS = 2 ** 26
MAX_SCAN_BOX_CELLS = 2 ** 21
MAX_RAYS = 2 ** 16
#: what a header may state the world lacks: lines, characters per line
MAX_WORLD_ITEMS = 64
MAX_WORLD_TEXT = 400
#: a heading matches another modulo 2 pi within this (rad) at most; see heading_tolerance
HEADING_TOL_RAD = 1e-12
_LINK = {"record", "index", "prev", "hash"}
_HASH_SUFFIX = re.compile(rb',"hash":"([0-9a-f]{64})"\}$')

SignatureCheck = Callable[[bytes, bytes], bool]


def encode_record(record: dict) -> bytes:
    """One record's line (without its ``\n``): the canonical text of ``record`` without ``hash``, then the
    SHA-256 of those bytes as its last member."""
    body = strict_json.encode({k: v for k, v in record.items() if k != "hash"}).encode("utf-8")
    return body[:-1] + b',"hash":"' + hashlib.sha256(body).hexdigest().encode() + b'"}'


def split_lines(data: bytes) -> list[bytes]:
    """The lines of a log file's bytes: a leading UTF-8 byte-order mark dropped, split at ``\n`` only (a
    ``\r`` before it dropped), the empty piece after a final ``\n`` dropped."""
    lines = data.removeprefix(b"\xef\xbb\xbf").split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    return [ln.removesuffix(b"\r") for ln in lines]


def decode_line(line: bytes | str, where: str) -> tuple[dict, str]:
    """A line's record (``hash`` included, as recorded) and the SHA-256 of its bytes without the ``hash``
    member.  InvalidArgument (naming ``where``) for a line that is not one canonical record text."""
    raw = line.encode("utf-8") if isinstance(line, str) else bytes(line)
    if not raw.strip():
        raise InvalidArgument(where, "is blank (one record per line, nothing between them)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidArgument(where, f"is not UTF-8 (byte {exc.start}: {raw[exc.start:exc.start + 1]!r})") from None
    record = strict_json.decode(text, where)
    if not isinstance(record, dict):
        raise InvalidArgument(where, f"must be a JSON object (a record), got {show(record)}")
    m = _HASH_SUFFIX.search(raw)
    if m is None:
        raise InvalidArgument(f"{where}.hash", 'must be the last member, written ,"hash":"<64 lowercase hex digits>"}')
    body = raw[:m.start()] + b"}"
    canon = strict_json.encode({k: v for k, v in record.items() if k != "hash"}).encode("utf-8")
    if body != canon:
        at = next((i for i, (a, b) in enumerate(zip(body, canon, strict=False)) if a != b), min(len(body), len(canon)))
        raise InvalidArgument(where, f"is not in canonical form (it differs from the canonical text at byte {at}: "
                                     "sorted keys, no white space, numbers as exact decimals)")
    return record, hashlib.sha256(body).hexdigest()


def heading_tolerance(footprint: Footprint) -> float:
    """How far (rad) two headings may differ modulo 2 pi and still count as one: the rotation moves no
    vertex more than POSE_ROUNDING_M (the pose rounding every verdict already allows), and never more than
    HEADING_TOL_RAD -- enough for a heading written as theta + 2 pi (a few ulps of 2 pi)."""
    return min(HEADING_TOL_RAD, POSE_ROUNDING_M / footprint.circumradius)


@dataclass(frozen=True)
class EpisodeVerdict:
    """What an episode log certifies.

    ``verdict``: "certified" (sound argument, under ``assumptions``), "conditional" (paper argument: holds
    only if H1 does), "uncertified" (AWGS: nothing to certify) or "violated" (``problems`` name the record
    and the check).  ``steps`` counts the step records, ``executed`` the executed ones.  ``claims`` are
    what the argument rests on, each value written exactly (floats as their shortest round-trip decimal);
    ``header_digest`` is the header line's hash, so two verdicts can be compared.  ``signed_by``: the
    header's key id (None: unsigned); ``signatures_checked``: whether every signature was checked against
    a key with that id.
    """

    verdict: str
    mode: str
    assumptions: tuple[str, ...]
    steps: int
    executed: int
    problems: tuple[str, ...]
    claims: tuple[tuple[str, str], ...] = ()
    header_digest: str = ""
    signed_by: str | None = None
    signatures_checked: bool = False
    run_id: str | None = None
    #: where a scan contradicted the map (the static world, or the stated obstacle speed, proved false there) and
    #: where the map was rebuilt: the argument holds up to each such step
    world_changes: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.verdict != "violated"

    @property
    def signature(self) -> str:
        """Whether the log is signed and whether its signatures were checked, in words."""
        return ("unsigned" if self.signed_by is None else f"signed by key {self.signed_by}, " +
                ("every signature checked" if self.signatures_checked else "signatures NOT checked (give --key)"))

    def __str__(self) -> str:
        head = (f"{self.verdict.upper()} ({self.mode} mode, {self.steps} steps, {self.executed} executed; "
                f"{self.signature})")
        if self.problems:
            return head + "\n" + "\n".join(f"  {p}" for p in self.problems)
        sig = self.signature
        lines = [f"  assumes: {a}" for a in self.assumptions]
        lines += [f"  world changed: {c}" for c in self.world_changes]
        lines += [f"  {name}: {value}" for name, value in self.claims]
        lines += [f"  header sha256: {self.header_digest}", f"  signature: {sig}"]
        return head + "\n" + "\n".join(lines)


def verify_log(data: bytes, *, signature_check: SignatureCheck | None = None, key_id: str | None = None
               ) -> list[EpisodeVerdict]:
    """Every episode of a log file's bytes (each starts at a header), verified as a whole.  The first line
    must be a header: a file of records without one is malformed, never a list of certificates."""
    lines = split_lines(data)
    if not lines:
        raise InvalidArgument("line 1", "the log is empty")
    decoded = [decode_line(line, f"line {n}") for n, line in enumerate(lines, 1)]
    starts = [n for n, (r, _) in enumerate(decoded) if r.get("record") == "header"]
    if not starts or starts[0] != 0:
        raise InvalidArgument("line 1", f"must be the header of a {FORMAT} log (record \"header\"), got "
                                        f"{show(decoded[0][0].get('record'))}: records without their header "
                                        "certify nothing")
    out = []
    for n, (a, b) in enumerate(zip(starts, starts[1:] + [len(lines)], strict=True)):
        try:
            out.append(_verify(decoded[a:b], signature_check, key_id))
        except InvalidArgument as exc:
            raise InvalidArgument(f"episode {n} (line {a + 1} on): {exc.field}", str(exc).split(": ", 1)[-1]
                                  ) from None
    return _replays(out)


def _replays(verdicts: list[EpisodeVerdict]) -> list[EpisodeVerdict]:
    """An episode whose header is byte for byte an earlier one's (a copy), or that reuses an earlier episode's
    run id, in one file: violated, naming the earlier one -- a second run has a header of its own."""
    out, seen_digest, seen_run = [], {}, {}
    for n, v in enumerate(verdicts):
        why = (f"episode {n} repeats episode {seen_digest[v.header_digest]} (the same header, byte for byte: a "
               "replayed copy, not a second run)" if v.header_digest in seen_digest else
               f"episode {n} reuses the run id {v.run_id} of episode {seen_run[v.run_id]}"
               if v.run_id is not None and v.run_id in seen_run else "")
        seen_digest.setdefault(v.header_digest, n)
        if v.run_id is not None:
            seen_run.setdefault(v.run_id, n)
        out.append(dataclasses.replace(v, verdict="violated", problems=(why, *v.problems),
                                       signatures_checked=False) if why else v)
    return out


def verify_episode(lines: Sequence[bytes | str], *, signature_check: SignatureCheck | None = None,
                   key_id: str | None = None) -> EpisodeVerdict:
    """Verify one episode log (its lines in file order, as :class:`rawsafe.EpisodeLog` hands them to its sink)
    as a whole; see the module docstring.

    ``signature_check(message, signature) -> bool`` checks one Ed25519 signature with the public key whose
    id is ``key_id`` (:func:`rawsafe.signing.signature_check` makes both); given, the log must be signed by
    that key and every signature must pass.

    Raises
    ------
    InvalidArgument
        A line is malformed (not the byte format or not the schema); the message names the record and the
        field.
    """
    if not isinstance(lines, (list, tuple)) or len(lines) < 2:
        raise InvalidArgument("episode", "must be a header, steps and a final record")
    return _verify([decode_line(line, f"record {k}") for k, line in enumerate(lines)], signature_check, key_id)


def _verify(decoded: list[tuple[dict, str]], signature_check: SignatureCheck | None, key_id: str | None
            ) -> EpisodeVerdict:
    records, own = [r for r, _ in decoded], [h for _, h in decoded]
    if len(records) < 2:
        raise InvalidArgument("episode", "must be a header, steps and a final record")
    for k, r in enumerate(records):
        one_of(r.get("record"), f"record {k}.record", KINDS)
    header = _header(records[0])
    mode, fp, signer = header["mode"], header["footprint"], header["signing_key"]
    last, signatures = _split_signatures(records, signer)
    steps = [_step(r, f"record {k}", mode, header) for k, r in enumerate(records[:last]) if 0 < k
             and r["record"] != "signature"]
    final = _final(records[last], f"record {last}", header)
    problems_in_time = []
    for s, after in zip(steps, steps[1:] + [final], strict=True):      # when each step's motions were over
        if "time" in s:
            s["next_time"] = max(after.get("time", s["time"]), s["time"])
            if after.get("time", s["time"]) < s["time"]:
                problems_in_time.append(f"{s['field']}: the next record's time {after['time']!r} s is before its "
                                        f"own, {s['time']!r} s")
    problems = _chain_problems(records, own) + problems_in_time
    problems += _signature_problems(signatures, signer, signature_check, key_id)
    problems += _continuity_problems(header, steps, final, last)
    problems += _outcome_problems(header, final, last)
    assumptions: tuple[str, ...] = ()
    changes: tuple[str, ...] = ()
    if not problems:        # a broken chain certifies nothing: the argument is replayed only on a whole one
        argument, assumptions, changes = _argument(mode, header, steps, fp)
        problems += argument
    executed = sum(s["executed"] for s in steps)
    if problems:
        verdict = "violated"
    else:
        verdict = {"sound": "certified", "paper": "conditional", "awgs": "uncertified"}[mode]
    if len(problems) > MAX_PROBLEMS:
        problems = problems[:MAX_PROBLEMS] + [f"... and {len(problems) - MAX_PROBLEMS} more"]
    return EpisodeVerdict(verdict, mode, assumptions, len(steps), executed, tuple(problems),
                          _claims(header, steps, executed), own[0], signer,
                          signature_check is not None and signer is not None and not problems, header["run_id"],
                          changes)


# ----------------------------------------------------------------------------- records
def _header(r: dict) -> dict:
    base = _LINK | {"format", "version", "mode", "policy", "units", "footprint", "start", "goal", "goal_tolerance",
                    "signing_key"}
    sound = {"assumptions", "sensor", "known_free_grid"}
    if r.get("record") != "header" or r.get("format") != FORMAT:
        raise InvalidArgument("record 0", f"must be a {FORMAT} header, got {show(r)}")
    if r.get("version") != VERSION:
        raise InvalidArgument("record 0.version", f"must be {VERSION}, got {show(r.get('version'))} (version 1 logs "
                                                  "hashed a re-encoding of their parsed values and are not verified "
                                                  "any more: record the episode again)")
    mode = one_of(r.get("mode"), "record 0.mode", MODES)
    d = json_object(r, "record 0", base | (sound if mode == "sound" else set()),
                    ({"bounds"} if mode == "sound" else set()) | {"run_id", "recorded_at"})
    if d["units"] != UNITS:
        raise InvalidArgument("record 0.units", f"must be {UNITS}, got {show(d['units'])}")
    typed(d["policy"], "record 0.policy", str)
    signer = d["signing_key"]
    if signer is not None and not (isinstance(signer, str) and re.fullmatch(r"[0-9a-f]{16}", signer)):
        raise InvalidArgument("record 0.signing_key", f"must be null or a 16-hex-digit key id, got {show(signer)}")
    fp = _footprint_field(d["footprint"])
    tol = number(d["goal_tolerance"], "record 0.goal_tolerance")
    if not tol > 0:
        raise InvalidArgument("record 0.goal_tolerance", f"must be > 0 m, got {tol!r}")
    run_id = d.get("run_id")
    if run_id is not None and not (isinstance(run_id, str) and re.fullmatch(r"[0-9a-f]{32}", run_id)):
        raise InvalidArgument("record 0.run_id", f"must be 32 lowercase hex digits, got {show(run_id)}")
    recorded_at = d.get("recorded_at")
    if recorded_at is not None and not (isinstance(recorded_at, str) and len(recorded_at) <= 64):
        raise InvalidArgument("record 0.recorded_at", f"must be a time stamp (text), got {show(recorded_at)}")
    out = {"mode": mode, "policy": d["policy"], "footprint": fp, "start": pose_field(d["start"], "record 0.start"),
           "goal": array(d["goal"], "record 0.goal", (2,)), "goal_tolerance": tol, "signing_key": signer,
           "run_id": run_id, "recorded_at": recorded_at}
    if mode == "sound":
        out.update(_sound_header(d))
    return out


def _sound_header(d: dict) -> dict:
    a = json_object(d["assumptions"], "record 0.assumptions", {"start_region", "sensor"}, {"world"})
    world = _world_items(a.get("world", []))
    reg = json_object(a["start_region"], "record 0.assumptions.start_region", {"centre", "radius"})
    sen = json_object(a["sensor"], "record 0.assumptions.sensor", {"min_corner_angle", "min_width"})
    radius = number(reg["radius"], "record 0.assumptions.start_region.radius")
    alpha = number(sen["min_corner_angle"], "record 0.assumptions.sensor.min_corner_angle")
    width = number(sen["min_width"], "record 0.assumptions.sensor.min_width")
    if not (radius >= 0 and 0 < alpha < math.pi and width > 0):
        raise InvalidArgument("record 0.assumptions", "need radius >= 0, 0 < min_corner_angle < pi, min_width > 0")
    s = json_object(d["sensor"], "record 0.sensor", {"ray_angles", "max_range", "full_circle", "offset"})
    g = json_object(d["known_free_grid"], "record 0.known_free_grid", {"extent", "cell"}, {"bands"})
    angles = array(s["ray_angles"], "record 0.sensor.ray_angles", (None,))
    if not 2 <= len(angles) <= MAX_RAYS:
        raise InvalidArgument("record 0.sensor.ray_angles", f"must have 2..{MAX_RAYS} rays, got {len(angles)}")
    max_range = number(s["max_range"], "record 0.sensor.max_range")
    extent = array(g["extent"], "record 0.known_free_grid.extent", (4,))
    cell = number(g["cell"], "record 0.known_free_grid.cell")
    if not (max_range > 0 and cell > 0 and extent[2] > extent[0] and extent[3] > extent[1]):
        raise InvalidArgument("record 0", "needs sensor.max_range > 0, known_free_grid.cell > 0 and an extent "
                                          "(x0, y0, x1, y1) with x0 < x1, y0 < y1")
    with np.errstate(all="ignore"):
        cells = float((np.ceil((extent[2] - extent[0]) / cell) + 1) * (np.ceil((extent[3] - extent[1]) / cell) + 1))
    if not cells <= MAX_GRID_CELLS:
        raise InvalidArgument("record 0.known_free_grid", f"asks for {cells:.3g} cells, more than the "
                                                          f"{MAX_GRID_CELLS} a log may ask for (extent "
                                                          f"{extent.tolist()}, cell {cell!r})")
    with np.errstate(all="ignore"):
        box = float((2 * np.float64(max_range) / cell + 2) ** 2)
    if not box <= MAX_SCAN_BOX_CELLS:
        raise InvalidArgument("record 0.known_free_grid.cell", f"{cell!r} m leaves {box:.3g} cells in one scan's box "
                                                               f"at max_range {max_range!r} m, more than "
                                                               f"{MAX_SCAN_BOX_CELLS}")
    bounds = _bounds_field(d.get("bounds"))
    aging = bounds.odometry is not None or bounds.moving
    if ("bands" in g) != aging:
        raise InvalidArgument("record 0.known_free_grid.bands", "must be given exactly when bounds.odometry or "
                                                                "bounds.obstacle_speed is (the evidence margins of an "
                                                                "argument whose evidence ages)")
    bands = None if not aging else \
        check_bands(array(g["bands"], "record 0.known_free_grid.bands", (None,)).tolist(),
                    "record 0.known_free_grid.bands")
    return {"assumptions": {"start_region": {"centre": array(reg["centre"], "record 0.assumptions.start_region.centre",
                                                             (2,)), "radius": radius},
                            "sensor": SensorAssumption(alpha, width), "bounds": bounds, "world": world},
            "sensor": {"ray_angles": angles, "max_range": max_range,
                       "full_circle": typed(s["full_circle"], "record 0.sensor.full_circle", bool),
                       "offset": array(s["offset"], "record 0.sensor.offset", (2,))},
            "grid": {"extent": extent, "cell": cell, "bands": bands}}


def _step(r: dict, field: str, mode: str, header: dict) -> dict:
    if r["record"] != "step":
        raise InvalidArgument(f"{field}.record", f"must be \"step\" (between the header and the final record), "
                                                 f"got {show(r['record'])}")
    keys = _LINK | {"pose", "executed", "motions", "certificates", "info"} | ({"ranges"} if mode == "sound" else set())
    d = json_object(r, field, keys, {"speed", "odometer", "time", "restart"} if mode == "sound" else set())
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
    if "speed" in d:
        out["speed"] = number(d["speed"], f"{field}.speed")
        if not 0 <= out["speed"] <= 1e3:
            raise InvalidArgument(f"{field}.speed", f"must be a speed in [0, 1000] (m/s or rad/s), got {d['speed']!r}")
    if mode == "sound" and header["assumptions"]["bounds"].odometry is not None:
        if "odometer" not in d:
            raise InvalidArgument(f"{field}.odometer", "is missing (odometry bounds: the odometer reading at the scan)")
        out["odometer"] = number(d["odometer"], f"{field}.odometer")
        if not 0 <= out["odometer"] <= 1e9:
            raise InvalidArgument(f"{field}.odometer", f"must be a reading in [0, 1e9] m, got {d['odometer']!r}")
    if mode == "sound":
        bounds = header["assumptions"]["bounds"]
        if "time" in d or bounds.moving:
            out["time"] = _time_field(d, field, "the time (s) of its scan: moving obstacles")
        if bounds.moving and executed and "speed" not in d:
            raise InvalidArgument(f"{field}.speed", "is missing (moving obstacles: the speed it brakes from)")
        if "restart" in d:
            reg = json_object(d["restart"], f"{field}.restart", {"centre", "radius"})
            out["restart"] = {"centre": array(reg["centre"], f"{field}.restart.centre", (2,)),
                              "radius": number(reg["radius"], f"{field}.restart.radius")}
            if not 0 <= out["restart"]["radius"] <= 1e3:
                raise InvalidArgument(f"{field}.restart.radius", f"must be in [0, 1000] m, got {reg['radius']!r}")
        n = len(header["sensor"]["ray_angles"])
        ranges = d["ranges"]
        if not isinstance(ranges, list) or len(ranges) != n:
            raise InvalidArgument(f"{field}.ranges", f"must be a list of {n} ranges (null: nothing within range), "
                                                     f"got {show(ranges)}")
        out["ranges"] = np.array([math.inf if v is None else number(v, f"{field}.ranges[{i}]")
                                  for i, v in enumerate(ranges)], dtype=float)
    return out


def _final(r: dict, field: str, header: dict) -> dict:
    if r["record"] != "final":
        raise InvalidArgument(f"{field}.record", f"must be \"final\" (a log cut short certifies nothing), got "
                                                 f"{show(r['record'])}")
    d = json_object(r, field, _LINK | {"pose", "status", "reason", "info"}, {"time"})
    if not isinstance(d["info"], dict):
        raise InvalidArgument(f"{field}.info", f"must be a JSON object, got {show(d['info'])}")
    typed(d["reason"], f"{field}.reason", str)
    out = {"pose": pose_field(d["pose"], f"{field}.pose"), "status": one_of(d["status"], f"{field}.status", STATUSES)}
    if "time" in d or header["mode"] == "sound" and header["assumptions"]["bounds"].moving:
        out["time"] = _time_field(d, field, "the time (s) the episode ended: moving obstacles")
    return out


def _time_field(d: dict, field: str, why: str) -> float:
    if "time" not in d:
        raise InvalidArgument(f"{field}.time", f"is missing ({why})")
    t = number(d["time"], f"{field}.time")
    if not 0 <= t <= 1e9:
        raise InvalidArgument(f"{field}.time", f"must be a time in [0, 1e9] s, got {d['time']!r}")
    return t


def _split_signatures(records: list[dict], signer: str | None) -> tuple[int, list[tuple[int, dict]]]:
    """The index of the final record, and the signature records with their index.  Unsigned logs have none;
    a signed log ends with one, right after the final record, and may have checkpoints between steps."""
    signatures = [(k, r) for k, r in enumerate(records) if r["record"] == "signature"]
    for k, r in signatures:
        json_object(r, f"record {k}", _LINK | {"key_id", "signature"})
        typed(r["key_id"], f"record {k}.key_id", str)
        if not (isinstance(r["signature"], str) and re.fullmatch(r"[0-9a-f]{128}", r["signature"])):
            raise InvalidArgument(f"record {k}.signature", "must be 128 lowercase hex digits (an Ed25519 signature)")
        if k > 0 and records[k - 1]["record"] in ("header", "signature"):
            raise InvalidArgument(f"record {k}", "a signature follows a step or the final record (one per checkpoint)")
    if signer is None and signatures:
        raise InvalidArgument(f"record {signatures[0][0]}", "is a signature, but the header names no signing_key")
    last = len(records) - 1
    if signer is not None:
        if records[last]["record"] != "signature":
            raise InvalidArgument(f"record {last}", "must be the signature of the final record: the header says the "
                                                    f"log is signed by {signer} (a signed log cut short?)")
        last -= 1
    if records[last]["record"] != "final" or last < 1:
        raise InvalidArgument(f"record {last}", "must be the final record (a log cut short certifies nothing)")
    return last, signatures


# ----------------------------------------------------------------------------- the checks
def _chain_problems(records: list[dict], own: list[str]) -> list[str]:
    out = []
    prev = None
    for k, r in enumerate(records):
        if r["index"] != k or isinstance(r["index"], bool):
            out.append(f"record {k}: index {show(r['index'])}, expected {k} (a record is missing, repeated or moved)")
        if r["prev"] != prev:
            out.append(f"record {k}: prev is not the hash of record {k - 1}" if k else "record 0: prev must be null")
        if r["hash"] != own[k]:
            out.append(f"record {k}: hash does not match its bytes (edited after it was written)")
        prev = r["hash"]
    return out


def _signature_problems(signatures: list[tuple[int, dict]], signer: str | None,
                        signature_check: SignatureCheck | None, key_id: str | None) -> list[str]:
    if signature_check is None:
        return []
    if signer is None:
        return [f"record 0: the log is not signed (a key {key_id} was given)"]
    out = [f"record 0: signed by key {signer}, not by the key given ({key_id})"] if signer != key_id else []
    for k, r in signatures:
        if r["key_id"] != signer:
            out.append(f"record {k}: signed by key {r['key_id']}, the header says {signer}")
        elif not signature_check(SIGNATURE_CONTEXT + r["prev"].encode("ascii"), bytes.fromhex(r["signature"])):
            out.append(f"record {k}: the signature does not verify with key {key_id} (the records before it were "
                       "changed, or another key signed them)")
    return out


def _continuity_problems(header: dict, steps: list[dict], final: dict, last: int) -> list[str]:
    """Each motion starts where the one before ended; a step starts there too or, under stated bounds, within
    the jump they allow after the motions since the step before (re-localised, or the odometry's drift); the
    poses recorded while nothing is driven lie within the bounds' standstill distance of each other; under
    odometry every step's odometer reads at least the travel driven before it."""
    out = []
    tol = heading_tolerance(header["footprint"])
    bounds = header.get("assumptions", {}).get("bounds", EXACT)
    here, driven, still = header["start"], [], [header["start"]]
    odometer = 0.0
    for s in steps:
        travelled = None
        if bounds.odometry is not None:     # the verifier's own reading where the record's is less (reported)
            least = odometer + bounds.odometry.travel(driven) if driven else odometer
            if s["odometer"] < least * (1 - 1e-12) - 1e-12:
                out.append(f"{s['field']}: the odometer reads {s['odometer']!r} m, less than the {least!r} m "
                           "travelled before it")
            s["odometer"] = max(s["odometer"], least)
            travelled, odometer = s["odometer"] - odometer, s["odometer"]
        jump = bounds.jump(driven, travelled)
        if not _same_pose(s["pose"], here, tol) and not _jump_allowed(s["pose"], here, bounds, jump, tol):
            allowed = "" if bounds.exact else (f" (more than the stated bounds allow: {jump[0]!r} m, "
                                                f"{jump[1]!r} rad)")
            out.append(f"{s['field']}: the step starts at {_tuple(s['pose'])}, the robot is at {_tuple(here)}"
                       + allowed)
        if not bounds.exact:
            still = [s["pose"]] if driven else still + [s["pose"]]
            out += _standstill_problems(s, still, bounds, tol)
        here = s["pose"]
        driven = s["motions"]
        for i, m in enumerate(s["motions"]):
            if not _same_pose(m.start, here, tol):
                out.append(f"{s['field']}: motion {i} starts at {_tuple(m.start)}, the robot is at {_tuple(here)}")
            here = m.end
    if not _same_pose(final["pose"], here, tol):
        out.append(f"record {last}: the final pose {_tuple(final['pose'])} is not where the last motion ended, "
                   f"{_tuple(here)}")
    return out


def _jump_allowed(pose: Pose, here: Pose, bounds: ErrorBounds, jump: tuple[float, float], tol: float) -> bool:
    """A step within ``jump`` (m, rad; + tol for the heading) of where the robot was."""
    if bounds.exact:
        return False
    moved, turned = pose.gap(here)
    return moved <= jump[0] and turned <= jump[1] + tol


def _standstill_problems(s: dict, still: list[Pose], bounds: ErrorBounds, tol: float) -> list[str]:
    """The step's pose against every pose recorded since the robot last moved: one true pose, so they lie within
    ``bounds.standstill`` of each other (a log whose pose walks while nothing is driven proves a bound false)."""
    far_m, far_rad = bounds.standstill
    for p in still[:-1]:
        d, turned = p.gap(s["pose"])
        if d > far_m or turned > far_rad + tol:
            return [f"{s['field']}: the step starts at {_tuple(s['pose'])}, {d!r} m and {turned!r} rad from "
                    f"{_tuple(p)}, recorded since the robot last moved: more than the stated bounds allow at a "
                    f"standstill ({far_m!r} m, {far_rad!r} rad)"]
    return []


def _outcome_problems(header: dict, final: dict, last: int) -> list[str]:
    pose, goal = final["pose"], header["goal"]
    odometry = header["mode"] == "sound" and header["assumptions"]["bounds"].odometry is not None
    if final["status"] == "reached" and not odometry:       # an odometry log cannot place the map-frame goal
        d = math.hypot(pose.x - goal[0], pose.y - goal[1])
        if not d <= header["goal_tolerance"]:
            return [f"record {last}: status \"reached\", but the final pose is {d!r} m from the goal "
                    f"(goal_tolerance {header['goal_tolerance']!r} m)"]
    if final["status"] == "collided" and header["mode"] != "awgs":
        return [f"record {last}: status \"collided\" contradicts the log's own {header['mode']} argument (the "
                "evidence or its assumptions were false)"]
    return []


def _argument(mode: str, header: dict, steps: list[dict], fp: Footprint
              ) -> tuple[list[str], tuple[str, ...], tuple[str, ...]]:
    """The mode's argument on a whole chain: its problems, the assumptions it rests on and where the world
    contradicted the map."""
    if mode == "sound":
        region, sensor = header["assumptions"]["start_region"], header["assumptions"]["sensor"]
        bounds = header["assumptions"]["bounds"]
        problems, changes = _sound_problems(header, steps, fp)
        world = (f"anything in the world moves at <= {bounds.obstacle_speed!r} m/s, each scan taken at its step's "
                 "time (passive safety: the robot is at rest before anything moving that fast can reach it)"
                 if bounds.moving else "the world is static: space a scan showed free stays free (a scan that "
                                       "contradicts it ends the argument)")
        return problems, (
            f"the disc of radius {region['radius']!r} m about {tuple(region['centre'].tolist())!r} "
            "was free at the start",
            f"obstacles are convex pieces with corner angles >= {sensor.min_corner_angle!r} rad "
            f"({math.degrees(sensor.min_corner_angle):.6g} deg), each at least {sensor.min_width!r} m wide "
            "(sensor assumption S)",
            _scan_assumption(bounds), world, *header["assumptions"]["world"]), tuple(changes)
    if mode == "paper":
        return _paper_problems(steps, fp), ("H1: every obstacle inside each ellipse was sensed (not checked; the "
                                            "paper's argument needs it)",), ()
    return [], (), ()


def _world_items(items: object) -> tuple[str, ...]:
    """The header's ``assumptions.world`` lines, each as the verdict states it."""
    if not isinstance(items, list) or len(items) > MAX_WORLD_ITEMS or \
            not all(isinstance(t, str) and 0 < len(t) <= MAX_WORLD_TEXT for t in items):
        raise InvalidArgument("record 0.assumptions.world", f"must be a list of at most {MAX_WORLD_ITEMS} texts of "
                                                            f"1..{MAX_WORLD_TEXT} characters, got {show(items)}")
    return tuple(f"the world stands for the real one, save: {t}" for t in items)


def _scan_assumption(bounds: ErrorBounds) -> str:
    braking = (f"; the robot brakes at >= {bounds.decel!r} m/s^2 (rad/s^2 turning) along its last motion from the "
               "recorded speed" if bounds.decel > 0 else "")
    if bounds.odometry is not None:
        return (f"each scan was taken at its step's odometry pose and odometer reading, from the sensor offset stated; "
                f"{bounds.odometry.describe()} between any two instants; each range within {bounds.range_m!r} m of the "
                f"truth, each executed path within {bounds.tracking_m!r} m of the recorded motion (the localiser is "
                "not part of the argument: a final \"reached\" is its word, not checked)" + braking)
    if bounds == ErrorBounds(decel=bounds.decel, latency=bounds.latency, obstacle_speed=bounds.obstacle_speed):
        return ("each scan was taken at its step's pose, from the sensor offset stated, and its ranges are exact; "
                "each motion was driven as recorded" + (braking or " (exact pose and ranges, the path followed "
                                                                   "exactly, instant stop)"))
    return (f"each step's true pose is within {bounds.pose_m!r} m and {bounds.pose_rad!r} rad of its recorded pose, "
            f"each range within {bounds.range_m!r} m of the truth, each executed path within {bounds.tracking_m!r} m "
            "of the recorded motion (stated error bounds)" + braking)


def _sound_problems(header: dict, steps: list[dict], fp: Footprint) -> tuple[list[str], list[str]]:
    """The sound argument replayed step by step: its problems, and where the world contradicted the map (each
    such step, and each map rebuilt after it, in words)."""
    region, bounds = header["assumptions"]["start_region"], header["assumptions"]["bounds"]
    known = _fresh_map(header, region)
    out: list[str] = []
    changes: list[str] = []
    epoch, change = 0, None         # the first step of the current map; the step that contradicted it (index)
    for k, s in enumerate(steps):
        try:
            known.advance(s.get("odometer", known.odometer), s.get("time"))
        except InvalidArgument as exc:
            out.append(f"{s['field']}: {exc}")
            return out, changes
        seen = "" if change is not None else _world_change(header, s, known, _region(header, steps, epoch))
        if not _add_scan(header, s, known, out):
            return out, changes
        seen = seen or ("" if change is not None else known.vacated)
        if seen:                        # the evidence before this step is consistent: checked as a whole
            if not bounds.moving:
                out += _contradictions(header, steps[epoch:k], _replayed(header, steps, epoch, k),
                                       _region(header, steps, epoch))
            change = k
            changes.append(f"{s['field']}: {seen}: certified up to this step; no motion after it unless a map is "
                           "rebuilt")
        if "restart" in s:
            if change is None:
                out.append(f"{s['field']}: rebuilds its map, but no scan has contradicted the map")
                return out, changes
            r = s["restart"]
            known, epoch, change = _fresh_map(header, r, s), k, None
            changes.append(f"{s['field']}: the map rebuilt from this scan, assuming the disc of radius "
                           f"{r['radius']!r} m about {tuple(r['centre'].tolist())!r} free")
            if not _add_scan(header, s, known, out):
                return out, changes
        if not s["executed"]:
            continue
        if change is not None and (k > change or not bounds.latency > 0):
            out.append(f"{s['field']}: drives after the world contradicted the map at {steps[change]['field']} "
                       f"({changes[-1].split(': ', 1)[1].split(': certified up to')[0]})")
            continue
        motions = list(s["motions"])
        if bounds.decel > 0:            # passive safety: its stopping motion too
            if "speed" not in s:
                out.append(f"{s['field']}: no speed recorded, so its stopping motion under the stated braking "
                           "cannot be checked")
                continue
            motions.append(bounds.stopping_motion(motions[-1], s["speed"]))
        until = None
        if bounds.moving:               # at rest by: the next record's time, the latency, braking
            until = s["next_time"] + bounds.latency + bounds.rest_time(s["speed"])
        check = known.motion_clear(fp, motions, until=until)
        if not check.passed:
            why = check.detail or f"margin {check.margin:g} m"
            out.append(f"{s['field']}: motion_in_known_free failed ({why})"
                       + (" with its stopping motion" if bounds.decel > 0 else "")
                       + (f" (at rest by {until!r} s)" if until is not None else ""))
    if change is None and not bounds.moving:
        out += _contradictions(header, steps[epoch:], known, _region(header, steps, epoch))
    return out, changes


def _region(header: dict, steps: list[dict], epoch: int) -> dict:
    """The free disc the current map started from: the stated start region, or the rebuilt map's."""
    return steps[epoch]["restart"] if "restart" in steps[epoch] else header["assumptions"]["start_region"]


def _add_scan(header: dict, s: dict, known: KnownFree, out: list[str]) -> bool:
    """Add step ``s``'s scan to ``known``; False (the problem in ``out``) when it cannot be added."""
    sensor = header["sensor"]
    try:
        known.add_scan(_sensor_at(s["pose"], sensor), s["pose"].theta, sensor["ray_angles"], s["ranges"],
                       sensor["max_range"], sensor["full_circle"], float(np.hypot(*sensor["offset"])))
    except InvalidArgument as exc:
        out.append(f"{s['field']}: the scan cannot be added: {exc}")
        return False
    return True


def _replayed(header: dict, steps: list[dict], epoch: int, k: int) -> KnownFree:
    """The map of steps[epoch:k] alone (from the epoch's free disc), as it stood before step k."""
    known = _fresh_map(header, _region(header, steps, epoch), steps[epoch] if epoch else None)
    for s in steps[epoch:k]:
        known.advance(s.get("odometer", known.odometer), s.get("time"))
        _add_scan(header, s, known, [])
    return known


def _fresh_map(header: dict, region: dict, at: dict | None = None) -> KnownFree:
    """The known-free map of the header's grid, bounds and sensor assumption, with ``region`` (a disc) free at
    step ``at``'s odometer reading and time (default the start)."""
    grid = header["grid"]
    try:
        known = KnownFree(tuple(grid["extent"]), grid["cell"], header["assumptions"]["sensor"],
                          header["assumptions"]["bounds"], grid["bands"])
    except InvalidArgument as exc:
        raise InvalidArgument(f"record 0.known_free_grid.{exc.field}", str(exc).split(": ", 1)[-1]) from None
    if at is not None:
        known.advance(at.get("odometer", 0.0), at.get("time"))
    known.add_disc(region["centre"], region["radius"])
    return known


def _sensor_at(pose: Pose, sensor: dict) -> np.ndarray:
    """Where the sensor is (m, world frame) at the robot's ``pose``: its body-frame offset moved by the pose
    (the arithmetic of Pose.to_world, as the recorder's)."""
    return pose.to_world(sensor["offset"][None])[0]


def _returns(header: dict, s: dict) -> tuple[np.ndarray, np.ndarray]:
    """A step's recorded returns (0 < range <= max_range): the mask over its rays and the points (m)."""
    sensor = header["sensor"]
    return scan_returns(_sensor_at(s["pose"], sensor), s["pose"].theta, sensor["ray_angles"], s["ranges"],
                        sensor["max_range"])


def _lever(header: dict) -> float:
    """How far (m) a return, and the cells of any scan, lie from the scan's position: |offset| + max_range."""
    return float(np.hypot(*header["sensor"]["offset"])) + header["sensor"]["max_range"]


def _free_returns(header: dict, s: dict, p: np.ndarray, known: KnownFree) -> tuple[np.ndarray, np.ndarray]:
    """The map's test (KnownFree.free_returns) of a step's returns ``p``: a return and the cells of any scan lie
    within |offset| + max_range of the scan's position."""
    slack = header["assumptions"]["bounds"].range_m + HIT_TOLERANCE_M
    return known.free_returns(p, s.get("odometer", 0.0), s.get("time", 0.0), _lever(header), slack)


def _world_change(header: dict, s: dict, known: KnownFree, region: dict) -> str:
    """Why step ``s``'s scan contradicts the map built before it (KnownFree.world_change), or ""."""
    sensor = header["sensor"]
    return known.world_change(_sensor_at(s["pose"], sensor), s["pose"].theta, sensor["ray_angles"], s["ranges"],
                              sensor["max_range"], float(np.hypot(*sensor["offset"])),
                              (region["centre"], region["radius"]), s.get("odometer", 0.0), s.get("time", 0.0))


def _contradictions(header: dict, steps: list[dict], known: KnownFree, region: dict) -> list[str]:
    """Recorded returns (0 < range <= max_range) inside the stated start region, or where the map built from all
    of ``steps`` holds free space (KnownFree.free_returns, the ages taken either way): the evidence contradicts
    itself or the sensor assumption.  An honest return lies on an obstacle, which every known cell keeps MARGIN_M
    away from."""
    out: list[str] = []
    for s in steps:
        hit, p = _returns(header, s)
        if not hit.any():
            continue
        in_disc = known.in_region(p, (region["centre"], region["radius"]), s.get("odometer", 0.0), _lever(header))
        in_known, ij = _free_returns(header, s, p, known)
        out += _contradiction_lines(s, hit, p, in_disc, in_known, ij)
    return out


def _contradiction_lines(s: dict, hit: np.ndarray, p: np.ndarray, in_disc: np.ndarray, in_known: np.ndarray,
                         ij: np.ndarray) -> list[str]:
    out, rays = [], np.flatnonzero(hit)
    for k in np.flatnonzero(in_disc | in_known)[:3]:
        where = "inside the stated start region" if in_disc[k] else f"in cell {tuple(ij[k].tolist())}, which " \
                                                                     "a scan showed free"
        out.append(f"{s['field']}: ray {int(rays[k])} records a return at {tuple(p[k].tolist())}, {where} "
                   "(contradictory evidence)")
    return out


def _motion_counts(steps: list[dict]) -> str:
    """How the robot moved: executed motions by kind (a car's lines and arcs, a diff-drive base's turns)."""
    kinds = [type(m).__name__ for s in steps for m in s["motions"]]
    names = {"LineMotion": "lines", "ArcMotion": "arcs", "TurnMotion": "turns on the spot"}
    return ", ".join(f"{kinds.count(k)} {n}" for k, n in names.items())


def _claims(header: dict, header_steps: list[dict], executed: int) -> tuple[tuple[str, str], ...]:
    """Everything the verdict rests on, written exactly (repr: the shortest decimal that reads back as the
    double)."""
    steps = len(header_steps)
    fp, start = header["footprint"], header["start"]
    claims = [("mode", header["mode"]), ("policy", repr(header["policy"])),
              ("footprint (m, body frame)", f"a disc of radius {fp.radius!r}" if isinstance(fp, Disc)
               else repr(fp.vertices.tolist())),
              ("start pose (x m, y m, theta rad)", repr(_tuple(start))),
              ("goal (m)", repr(header["goal"].tolist())), ("goal tolerance (m)", repr(header["goal_tolerance"])),
              ("steps", f"{steps} ({executed} executed)"), ("motions", _motion_counts(header_steps))]
    if header["run_id"] is not None or header["signing_key"] is not None:
        claims.append(("run", f"id {header['run_id']}, recorded at {header['recorded_at']}" if header["run_id"]
                       else "no run id (a copy of this signed episode cannot be told from a second run)"))
    if header["mode"] == "sound":
        region, a = header["assumptions"]["start_region"], header["assumptions"]["sensor"]
        sensor, grid = header["sensor"], header["grid"]
        angles = sensor["ray_angles"].tolist()
        gaps = np.diff(sensor["ray_angles"])
        claims += [("start region", f"disc, centre {region['centre'].tolist()!r} m, radius {region['radius']!r} m"),
                   ("sensor assumption S", f"min_corner_angle {a.min_corner_angle!r} rad, min_width {a.min_width!r} m"),
                   ("sensor", f"{len(angles)} rays from {angles[0]!r} to {angles[-1]!r} rad about the heading"
                              + f", {float(gaps.min())!r} to {float(gaps.max())!r} rad apart"
                              + f", trusted to {sensor['max_range']!r} m, full circle {sensor['full_circle']}, "
                                f"at {tuple(sensor['offset'].tolist())!r} m in the body frame"),
                   ("known-free grid", f"extent {grid['extent'].tolist()!r} m, cell {grid['cell']!r} m"),
                   ("error bounds", header["assumptions"]["bounds"].describe()),
                   ("re-localisations", _relocalisations(header, header_steps))]
    return tuple(claims)


def _relocalisations(header: dict, steps: list[dict]) -> str:
    """How many steps start away from where the last motion ended, and the largest such jump."""
    here, jumps = header["start"], []
    for s in steps:
        p = s["pose"]
        gap = p.gap(here)
        if gap[0] > 0 or gap[1] > heading_tolerance(header["footprint"]):
            jumps.append(gap)
        here = s["motions"][-1].end if s["motions"] else p
    if not jumps:
        return "none"
    return (f"{len(jumps)}, the largest {max(j[0] for j in jumps)!r} m and {max(j[1] for j in jumps)!r} rad "
            "(each within what the stated bounds allow, or reported above)")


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


def _bounds_field(value) -> ErrorBounds:
    """The header's stated error bounds {pose_m, pose_rad, range_m, tracking_m, decel, latency[, odometry]};
    absent: none (the exact robot)."""
    if value is None:
        return EXACT
    d = json_object(value, "record 0.bounds", set(BOUND_FIELDS), {"odometry", "obstacle_speed"})
    drift = None
    if "odometry" in d:
        o = json_object(d["odometry"], "record 0.bounds.odometry", set(DRIFT_FIELDS))
        drift = OdometryDrift(**{k: number(o[k], f"record 0.bounds.odometry.{k}") for k in DRIFT_FIELDS})
    speed = number(d["obstacle_speed"], "record 0.bounds.obstacle_speed") if "obstacle_speed" in d else 0.0
    return ErrorBounds(**{k: number(d[k], f"record 0.bounds.{k}") for k in BOUND_FIELDS}, odometry=drift,
                       obstacle_speed=speed)


def _footprint_field(value) -> Footprint:
    """The header's body: vertices [[x, y], ...] (a convex polygon) or {"radius": r} (a :class:`Disc`)."""
    try:
        if isinstance(value, dict):
            return Disc(number(json_object(value, "record 0.footprint", {"radius"})["radius"], "radius"))
        return Footprint(array(value, "record 0.footprint", (None, 2)))
    except InvalidArgument as exc:
        raise InvalidArgument("record 0.footprint", str(exc).split(": ", 1)[-1]) from None


def _same_footprint(cert: dict, fp: Footprint) -> bool:
    got = array(cert["footprint"], "footprint", (None, 2))
    return got.shape == fp.vertices.shape and bool((got == fp.vertices).all())


def _same_pose(a: Pose, b: Pose, heading_tol: float = 0.0) -> bool:
    """The same position exactly and the same heading modulo 2 pi, within ``heading_tol`` (rad)."""
    return a.x == b.x and a.y == b.y and abs(math.remainder(a.theta - b.theta, 2 * math.pi)) <= heading_tol


def _tuple(p: Pose) -> tuple[float, float, float]:
    return (p.x, p.y, p.theta)

