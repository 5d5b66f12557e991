"""Fault injection: a catalogue of faults of the planner's untrusted stages (sensor, safety filter, the paper's
agent), the stages that inject them on a schedule of cycles, and the ``faults`` property (``rawsafe fuzz
--property faults``).

The property holds when, whatever the schedule: no exception escapes ``run_episode``; the episode log verifies
(certified in sound mode, conditional in paper mode, never violated); the sound mode does not collide; and the
episode ends at the first cycle with a fault the robot must not move on, as ``stopped-safe`` with a reason
that names it.  (A failed solve is such a fault in paper mode only: in sound mode the ellipse only ranks
waypoints.)
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.ellipse import Ellipse
from ..core.episode import verify_episode
from ..errors import SolverFailed
from ..filter import safety_filter
from ..io.scenario import Scenario
from ..modes import Mode
from ..planning import EpisodeStatus, PlannerConfig, RangeSensor, run_episode, shipped_policy
from ..planning.config import PolicyKind


@dataclass(frozen=True)
class Fault:
    """A fault of one stage: ``inject`` replaces the stage's output (sensor: ``inject(scan, previous_scan)``;
    filter: ``inject(scene, kwargs)``; policy: ``inject(feasible)``), ``cause`` is what the stop reason must
    say, ``sound_rides_through``: the sound mode does not need the stage (a failed solve); ``from_cycle``:
    the first cycle it can happen in."""

    stage: str
    inject: Callable
    cause: str
    sound_rides_through: bool = False
    from_cycle: int = 0


def _raise(exc: BaseException) -> Callable:
    def fault(*_):
        raise exc
    return fault


def _nan_ellipse(scene, kw):
    return Ellipse(P=[[math.nan, 0.0], [0.0, 1.0]], q=[0.0, 0.0], r=-1.0)


def _replace(**kw) -> Callable:
    return lambda s, prev: dataclasses.replace(s, **{k: v(s) for k, v in kw.items()})


FAULTS: dict[str, Fault] = {
    "sensor: all NaN": Fault("sensor", _replace(ranges=lambda s: np.full_like(s.ranges, np.nan)), "scan.ranges[0]"),
    "sensor: empty": Fault("sensor", _replace(ranges=lambda s: np.array([])), "one range per ray"),
    "sensor: negative": Fault("sensor", _replace(ranges=lambda s: -s.ranges - 0.1), "must be >= 0"),
    "sensor: the previous scan again": Fault("sensor", lambda s, prev: prev if prev is not None else s, "stale",
                                             from_cycle=1),
    "sensor: other ray angles": Fault("sensor", _replace(angles=lambda s: s.angles + 0.01), "ray angles"),
    "sensor: not a scan": Fault("sensor", lambda s, prev: s.ranges, "must be a RangeScan"),
    "sensor: bad no-return meaning": Fault("sensor", _replace(no_return=lambda s: "maybe"), "no_return"),
    "sensor: stops answering": Fault("sensor", _raise(TimeoutError("no scan within 0.1 s")),
                                     "sensing stage failed: TimeoutError"),
    "filter: RuntimeError": Fault("filter", _raise(RuntimeError("solver crashed")), "sdp stage failed: RuntimeError"),
    "filter: MemoryError": Fault("filter", _raise(MemoryError()), "sdp stage failed: MemoryError"),
    "filter: NaN ellipse": Fault("filter", _nan_ellipse, "sdp stage failed: InvalidArgument"),
    "filter: garbage": Fault("filter", lambda scene, kw: {"P": "I"}, "not a FilterResult"),
    "filter: SolverFailed": Fault("filter", _raise(SolverFailed("numerical breakdown")), "SolverFailed",
                                  sound_rides_through=True),
    "policy: out of range": Fault("policy", lambda f: len(f) + 5, "the policy chose"),
    "policy: infeasible": Fault("policy", lambda f: int(np.flatnonzero(~f)[0]) if (~f).any() else -1,
                                "the policy chose"),
    "policy: not an index": Fault("policy", lambda f: 2.5, "the policy chose"),
    "policy: raises": Fault("policy", _raise(ValueError("weights are NaN")), "policy stage failed: ValueError"),
}


class _ScheduledPolicy:
    """The paper's agent, except at scheduled calls."""

    def __init__(self, schedule: Mapping[int, Fault]) -> None:
        self.inner, self.schedule, self.calls = shipped_policy(), schedule, 0

    def choose(self, phi, feasible):
        fault, self.calls = self.schedule.get(self.calls), self.calls + 1
        return fault.inject(feasible) if fault else self.inner.choose(phi, feasible)


def faulty_config(sc: Scenario, cfg: PlannerConfig, schedule: Mapping[int, str]):
    """``cfg`` with its sensor, filter and (paper's agent) policy replaced by ones that inject the faults of
    ``schedule`` ({cycle: fault name}); returns (config, policy).  Stage calls are counted per stage, and
    the sensor and filter are called once per cycle, so call k is cycle k."""
    faults = {stage: {k: FAULTS[name] for k, name in schedule.items() if FAULTS[name].stage == stage}
              for stage in ("sensor", "filter", "policy")}
    lidar, last, solves = RangeSensor(cfg.fov, cfg.sensor_resolution), {}, []

    def sensor(pose, k):
        scan = lidar.read(sc.world, pose, k)
        fault = faults["sensor"].get(k)
        out = fault.inject(scan, last.get("scan")) if fault else scan
        last["scan"] = scan
        return out

    def solve(scene, **kw):
        fault = faults["filter"].get(len(solves))
        solves.append(1)
        return fault.inject(scene, kw) if fault else safety_filter(scene, **kw)

    policy = _ScheduledPolicy(faults["policy"]) if cfg.policy == PolicyKind.PAPER else None
    return dataclasses.replace(cfg, sensor=sensor, safety_filter=solve), policy


def faults_property(sc: Scenario, schedule: Mapping[int, str], mode: str | None = None,
                    policy: str | None = None) -> tuple[list[str], dict]:
    """The faults property (module docstring) of one scenario and fault schedule ({cycle: fault name}):
    its violations (empty: it holds) and the episode's summary."""
    cfg = PlannerConfig.from_scenario(sc, mode, policy)
    cfg, agent = faulty_config(sc, cfg, schedule)
    lines: list[bytes] = []
    try:
        res = run_episode(sc.world, sc.start, sc.goal, cfg, policy=agent, log=lines.append)
    except Exception as exc:  # the property: nothing escapes
        return [f"an exception escaped run_episode: {type(exc).__name__}: {exc}"], {"status": "raised"}
    out = []
    verdict = verify_episode(lines)
    expected = {Mode.SOUND: "certified", Mode.PAPER: "conditional", Mode.AWGS: "uncertified"}[cfg.mode]
    if verdict.verdict != expected:
        out.append(f"the episode log verifies {verdict.verdict}, not {expected}: {'; '.join(verdict.problems)}")
    if res.status == EpisodeStatus.COLLIDED and cfg.mode == Mode.SOUND:
        out.append(f"ground-truth collision at {res.collision_pose.as_tuple()}")
    applies = {k: FAULTS[n] for k, n in schedule.items()
               if not (cfg.mode == Mode.AWGS and FAULTS[n].stage == "filter")
               and not (cfg.policy != PolicyKind.PAPER and FAULTS[n].stage == "policy")
               and not (cfg.mode == Mode.SOUND and FAULTS[n].sound_rides_through) and k >= FAULTS[n].from_cycle}
    fatal = min(applies, default=None)
    if fatal is not None and fatal < len(res.steps):
        fault, last = applies[fatal], res.steps[-1]
        if len(res.steps) != fatal + 1 or last.safe:
            out.append(f"cycle {fatal}: the robot went on after '{schedule[fatal]}'")
        elif res.status != EpisodeStatus.STOPPED_SAFE or fault.cause not in res.reason:
            out.append(f"cycle {fatal}: the stop reason {res.reason!r} does not name '{schedule[fatal]}'")
    return out, {"status": str(res.status), "steps": len(res.steps), "reason": res.reason}


def replay(path: str, mode: str | None = None) -> tuple[list[str], dict]:
    """Re-run a faults counterexample file of ``rawsafe fuzz --property faults`` (its mode unless ``mode``)."""
    from ..io.scenario import scenario_from_dict

    doc = json.loads(Path(path).read_text())
    mode = mode or doc.get("mode", "sound")
    return faults_property(scenario_from_dict(doc["scenario"]), {int(k): v for k, v in doc["faults"]}, mode,
                           doc["policy"])


def fault_schedules(max_cycle: int = 12):
    """Hypothesis strategy: {cycle: fault name}, one to three faults in cycles 0 .. max_cycle."""
    from hypothesis import strategies as st

    return st.dictionaries(st.integers(0, max_cycle), st.sampled_from(sorted(FAULTS)), min_size=1, max_size=3)
