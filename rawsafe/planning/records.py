"""What an episode records: one frozen record per planning cycle, and the episode's outcome."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from ..core.footprint import Pose


class EpisodeStatus(StrEnum):
    """How an episode ended; ``collided`` is the ground truth's verdict, never the planner's."""

    REACHED = "reached"
    STOPPED_SAFE = "stopped-safe"
    STEP_LIMIT = "step-limit"
    OSCILLATION = "oscillation"
    COLLIDED = "collided"


class Stopwatch:
    """Milliseconds per named stage of one planning cycle (``with watch.stage("sdp"): ...``).  Stages do
    not nest (a stage inside another would be counted twice in the cycle's total).  ``failed`` names the
    stage an exception left, if any."""

    def __init__(self) -> None:
        self.ms: dict[str, float] = {}
        self._open: str | None = None
        self.failed: str | None = None

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        if self._open is not None:
            raise RuntimeError(f"stage {name!r} started inside stage {self._open!r}")
        self._open, t0 = name, time.perf_counter()
        try:
            yield
        except BaseException:
            self.failed = name
            raise
        finally:
            self._open = None
            self.ms[name] = self.ms.get(name, 0.0) + (time.perf_counter() - t0) * 1e3


@dataclass(frozen=True)
class StepRecord:
    """One planning cycle: the pose (m, m, rad), the cloud size, the chosen waypoint, the certified
    Delta-T (s), the world-frame ellipse, the solver report, whether the robot moved on a safe verdict,
    every certificate, per-stage milliseconds, a note, (sound mode) the known-free check, (first
    record) the assumptions the episode's safety claim rests on, and the executed motions."""

    step: int
    pose: tuple[float, float, float]
    n_points: int
    waypoint: tuple[float, float, float] | None
    dt: float
    ellipse: dict | None
    solve: dict | None
    safe: bool
    certificates: tuple[dict, ...]
    timings_ms: dict[str, float]
    note: str = ""
    #: sound mode: the known-free check of the executed motion (``Check.to_dict()``)
    known_free: dict | None = None
    assumptions: dict | None = None
    #: the executed motions (``motion_to_dict``: metres, radians), empty when the robot stopped
    motions: tuple[dict, ...] = ()

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["certificates"] = list(self.certificates)
        d["motions"] = list(self.motions)
        return d


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of an episode: status, reason, every cycle's record, the poses driven through and the
    path length (m); ``collision_pose`` when the ground truth found one."""

    status: EpisodeStatus
    reason: str
    steps: tuple[StepRecord, ...]
    trajectory: tuple[Pose, ...]
    path_length: float
    collision_pose: Pose | None = None
    #: what the safety claim rests on (``PlannerConfig.assumptions``)
    assumptions: dict | None = None
    #: the known-free map at the end (sound mode and the memory policy; not serialised)
    known_free: object | None = None
    #: with walkers: when (s) and where something walked into the robot standing still (not a collision of the
    #: robot's: passive safety), and how long the episode lasted (s)
    contacts_at_rest: tuple = ()
    time: float | None = None

    def summary(self) -> dict:
        times = [sum(s.timings_ms.values()) for s in self.steps]
        return {"status": str(self.status), "reason": self.reason, "steps": len(self.steps),
                "path_length_m": self.path_length, "collision_pose": None if self.collision_pose is None
                else list(self.collision_pose.as_tuple()),
                "step_ms_mean": float(np.mean(times)) if times else 0.0,
                "step_ms_sd": float(np.std(times)) if times else 0.0,
                "executed_steps": sum(bool(s.motions) for s in self.steps), "assumptions": self.assumptions,
                **({"time_s": self.time, "contacts_at_rest": [[t, list(p.as_tuple())] for t, p in
                                                              self.contacts_at_rest]} if self.time is not None
                   else {})}
