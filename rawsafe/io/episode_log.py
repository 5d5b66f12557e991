"""Writing an episode log (the byte format of :mod:`rawsafe.core.episode`), for rawsafe's planner or any other.

>>> from rawsafe import Footprint, LineMotion, Pose, verify_episode
>>> lines = []
>>> log = EpisodeLog(lines.append)
>>> log.header(mode="awgs", policy="straight", footprint=Footprint.square(1.0), start=Pose(0, 0, 0), goal=[5, 0],
...            goal_tolerance=0.5)
>>> log.step(Pose(0, 0, 0), [LineMotion(Pose(0, 0, 0), 1.0)])
>>> log.final(Pose(1, 0, 0), "step-limit", "one step")
>>> len(lines), verify_episode(lines).verdict
(3, 'uncertified')

Each record is sealed (index, previous hash, own hash) into its canonical line (bytes, without the ``\\n``) and
handed to ``sink`` at once, so a log written line by line verifies up to where a crash cut it.  With a
``signer`` (:class:`rawsafe.signing.Signer`, the ``sign`` extra) the header names its key and a signature
record follows every ``sign_every`` steps and always the final record, so a log cut short or resealed by
someone without the private key is detected.  Untrusted: ``rawsafe verify`` re-derives everything it
certifies from the lines.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from typing import Any, Protocol

import numpy as np

from ..core.bounds import BOUND_FIELDS
from ..core.drift import DRIFT_FIELDS
from ..core.episode import FORMAT, SIGNATURE_CONTEXT, UNITS, VERSION, encode_record
from ..core.footprint import Disc, Footprint, Pose
from ..core.known_free import KnownFree
from ..core.motion import Motion, motion_to_dict
from ..errors import InvalidArgument


class Signer(Protocol):
    """What signs a log: a key id (16 hex digits) and Ed25519 signatures of messages."""

    key_id: str

    def sign(self, message: bytes) -> bytes: ...


class EpisodeLog:
    """Seals records into a hash chain of canonical lines and hands each line (bytes) to ``sink``."""

    def __init__(self, sink: Callable[[bytes], None], *, signer: Signer | None = None, sign_every: int = 10) -> None:
        if isinstance(sign_every, bool) or not (isinstance(sign_every, int) and sign_every >= 1):
            raise InvalidArgument("sign_every", f"must be an integer >= 1, got {sign_every!r}")
        self.sink, self.prev, self.index = sink, None, 0
        self.signer, self.sign_every, self._unsigned_steps = signer, sign_every, 0
        self._drift, self._odometer = None, 0.0     # odometry bounds: the odometer each step records

    def _seal(self, record: dict) -> None:
        line = encode_record({**record, "index": self.index, "prev": self.prev})
        self.prev, self.index = line[-66:-2].decode("ascii"), self.index + 1    # the hash is the last member
        self.sink(line)

    def _signature(self) -> None:
        sig = self.signer.sign(SIGNATURE_CONTEXT + self.prev.encode("ascii"))
        self._seal({"record": "signature", "key_id": self.signer.key_id, "signature": sig.hex()})
        self._unsigned_steps = 0

    def header(self, *, mode: str, policy: str, footprint: Footprint, start: Pose, goal: Sequence[float],
               goal_tolerance: float, known: KnownFree | None = None,
               start_region: tuple[Sequence[float], float] | None = None, ray_angles: Sequence[float] | None = None,
               max_range: float | None = None, full_circle: bool = False,
               sensor_offset: Sequence[float] = (0.0, 0.0), world_lacks: Sequence[str] = ()) -> None:
        """The header.  ``goal_tolerance`` (m): how near the goal "reached" means.  Mode "sound" needs the
        known-free map as it was before the first scan (its grid and sensor assumption), the ``start_region``
        (centre, radius in m) assumed free, and the sensor's ``ray_angles`` (rad about the heading),
        ``max_range`` (m: the range the map trusts), ``full_circle`` and ``sensor_offset`` (x, y in m: where the
        sensor sits in the body frame; its yaw is in the ray angles); ``world_lacks``: what the world is assumed
        to lack (lines the verdict states, e.g. a world file's models that were not imported)."""
        rec = {"record": "header", "format": FORMAT, "version": VERSION, "mode": mode, "policy": policy,
               "units": dict(UNITS), "footprint": _body(footprint), "start": _plain(start.as_tuple()),
               "goal": _plain(goal), "goal_tolerance": float(goal_tolerance),
               "signing_key": None if self.signer is None else self.signer.key_id}
        if self.signer is not None:         # what makes this run's signed log unlike a copy of another
            rec["run_id"] = secrets.token_hex(16)
            rec["recorded_at"] = datetime.now(UTC).isoformat(timespec="milliseconds")
        if mode == "sound":
            centre, radius = start_region
            rec["assumptions"] = {"start_region": {"centre": _plain(centre), "radius": float(radius)},
                                  "sensor": {"min_corner_angle": float(known.assumption.min_corner_angle),
                                             "min_width": float(known.assumption.min_width)},
                                  **({"world": list(world_lacks)} if world_lacks else {})}
            rec["sensor"] = {"ray_angles": _plain(ray_angles), "max_range": float(max_range),
                             "full_circle": bool(full_circle), "offset": _plain(sensor_offset)}
            rec["known_free_grid"] = {"extent": _plain(known.extent), "cell": float(known.cell)}
            rec["bounds"] = {k: float(getattr(known.bounds, k)) for k in BOUND_FIELDS}
            drift = known.bounds.odometry
            if drift is not None:
                rec["bounds"]["odometry"] = {k: float(getattr(drift, k)) for k in DRIFT_FIELDS}
                self._drift, self._odometer = drift, 0.0
            if known.bounds.moving:
                rec["bounds"]["obstacle_speed"] = float(known.bounds.obstacle_speed)
            if known.bands is not None:
                rec["known_free_grid"]["bands"] = [float(b) for b in known.bands]
        self._seal(rec)

    def step(self, pose: Pose, motions: Sequence[Motion], *, ranges: Sequence[float] | None = None,
             certificates: Sequence[dict] = (), info: dict | None = None, speed: float | None = None,
             odometer: float | None = None, time: float | None = None,
             restart: tuple[Sequence[float], float] | None = None) -> None:
        """One cycle from ``pose``: the executed ``motions`` (none: the robot did not move), the scan's
        ``ranges`` (sound mode; m, inf for nothing within range), the mode's certificates, and ``info``
        (recorded, never verified: numpy values become plain numbers, non-finite ones strings); ``speed`` (m/s, or
        rad/s for a turn) at the end of the motions, from which the verifier checks the stopping motion when the
        header states braking.  Under odometry bounds each step records the ``odometer`` (m) at its scan:
        by default the travel (rawsafe.core.drift) of every motion recorded before it; a robot whose odometer
        reads more may give its own reading (the verifier takes the larger).  ``time`` (s): when its scan was
        taken (needed with moving obstacles); ``restart`` (centre, radius in m): the map is rebuilt from this scan
        and that disc, assumed free, after a scan contradicted it."""
        rec = {"record": "step", "pose": _plain(pose.as_tuple()), "executed": bool(motions),
               "motions": [_plain(motion_to_dict(m)) for m in motions], "certificates": _plain(list(certificates)),
               "info": _plain(dict(info or {}))}
        if ranges is not None:
            rec["ranges"] = [None if math.isinf(r) else float(r) for r in ranges]
        if speed is not None and motions:
            rec["speed"] = float(speed)
        if time is not None:
            rec["time"] = float(time)
        if restart is not None:
            rec["restart"] = {"centre": _plain(restart[0]), "radius": float(restart[1])}
        if self._drift is not None:
            self._odometer = max(self._odometer, float(odometer if odometer is not None else self._odometer))
            rec["odometer"] = self._odometer
            self._odometer += self._drift.travel(motions)
        self._seal(rec)
        self._unsigned_steps += 1
        if self.signer is not None and self._unsigned_steps >= self.sign_every:
            self._signature()

    def final(self, pose: Pose, status: str, reason: str, info: dict | None = None, time: float | None = None) -> None:
        """The final record: ``pose`` where the last executed motion ended, the outcome, and ``time`` (s; needed
        with moving obstacles) (then, signed, its signature)."""
        rec = {"record": "final", "pose": _plain(pose.as_tuple()), "status": status, "reason": reason,
               "info": _plain(dict(info or {}))}
        if time is not None:
            rec["time"] = float(time)
        self._seal(rec)
        if self.signer is not None:
            self._signature()


def _body(footprint: Footprint) -> Any:
    """The header's footprint: {"radius": r} for a Disc, else the vertices."""
    return {"radius": footprint.radius} if isinstance(footprint, Disc) else _plain(footprint.vertices)


def _plain(value: Any) -> Any:
    """``value`` as the plain JSON values the canonical writer takes: numpy arrays and scalars as lists, floats
    and ints; tuples as lists; a non-finite float as its repr string ("inf", "nan")."""
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.floating, float)):
        x = float(value)
        return x if math.isfinite(x) else repr(x)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
