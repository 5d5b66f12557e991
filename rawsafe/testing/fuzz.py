"""Property campaigns (``rawsafe fuzz``): hypothesis runs of a named property, in parallel, with replayable
counterexamples.

A campaign of E examples is cut into chunks of ``chunk`` examples; chunk k is one hypothesis run
seeded with ``seed + k`` (so a campaign is reproducible), on local processes or on the workers of
a Dask distributed cluster (``scheduler="tcp://..."``; ``pip install "rawsafe[distributed]"``).

Nothing found is lost when a campaign is killed: every violating example is written at once
(atomically, ``counterexamples/.latest-<chunk>.json``, overwritten only by a smaller one while
hypothesis shrinks), each chunk's shrunk counterexample is renamed to
``counterexamples/<property>-<mode>-<hash>.json`` (distinct examples = distinct hashes), and each
finished chunk is appended to ``campaign.jsonl`` (flushed and fsync'ed).  Episode and step
counterexamples are scenario files (``rawsafe run FILE``), filter ones scene files
(``rawsafe filter FILE``).  Hypothesis's example database (``hypothesis-db/<property>-<mode>``)
keeps them too; the first chunk of the next campaign in the same folder replays them first.
With a remote cluster, ``out`` must be on a file system the workers share; the client also
writes every counterexample the workers return.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

from ..errors import InvalidArgument
from ..modes import Mode
from ..parallel import run_tasks
from .properties import PROPERTIES, degenerate_property, episode_property, filter_property, step_property

#: Episode campaigns: steps per episode (the sound mode's 2000-episode campaign uses this).
EPISODE_STEPS = 30


@dataclass(frozen=True)
class Campaign:
    """What to run: property level (filter / step / episode), planner mode (sound / paper / awgs), examples,
    seed, output folder, examples per chunk, steps per episode."""

    level: str = "episode"
    mode: Mode = Mode.SOUND
    examples: int = 100
    seed: int = 0
    out: str = "rawsafe-fuzz"
    chunk: int = 5
    max_steps: int = EPISODE_STEPS

    def __post_init__(self) -> None:
        if self.level not in PROPERTIES:
            raise InvalidArgument("property", f"must be one of {PROPERTIES}, got {self.level!r}")
        object.__setattr__(self, "mode", Mode.parse(self.mode))
        if self.level == "step" and self.mode == Mode.AWGS:
            raise InvalidArgument("mode", "the step-level property needs an ellipse: 'sound' or 'paper'")
        for name in ("examples", "chunk", "max_steps"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise InvalidArgument(name, f"must be a positive integer, got {getattr(self, name)!r}")

    @property
    def key(self) -> str:
        return f"{self.level}-{self.mode}"


@dataclass(frozen=True)
class CampaignSummary:
    campaign: Campaign
    examples: int                # examples generated (before each chunk's first failure)
    evaluations: int             # property evaluations, shrinking included
    failing_chunks: int
    counterexamples: tuple[str, ...]   # distinct shrunk counterexample files
    outcomes: dict               # outcome of each generated example (episode status, or "raised")
    seconds: float
    seconds_to_first_failure: float | None   # from the campaign's start to the first violating example

    def table(self) -> str:
        c = self.campaign
        rows = [("property", c.level), ("mode", "-" if c.level in ("filter", "degenerate") else c.mode),
                ("examples run", str(self.examples)),
                ("evaluations incl. shrinking", str(self.evaluations)),
                ("chunks with a failure", str(self.failing_chunks)),
                ("distinct shrunk counterexamples", str(len(self.counterexamples))),
                ("time", f"{self.seconds:.1f} s"),
                ("time to first failure", "-" if self.seconds_to_first_failure is None
                 else f"{self.seconds_to_first_failure:.1f} s")]
        rows += [(f"outcome {k}", str(v)) for k, v in sorted(self.outcomes.items())]
        w = max(len(a) for a, _ in rows)
        return "\n".join(f"{a:<{w}}  {b}" for a, b in rows)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["campaign"] = asdict(self.campaign)
        return d


def _strategy(c: Campaign):
    from .strategies import degenerate_documents, scenarios, scene_documents

    mode = c.mode
    if c.level == "filter":
        return scene_documents()
    if c.level == "degenerate":
        return degenerate_documents()
    if c.level == "step":
        return scenarios(mode=mode, max_steps=2, random_footprint=True, random_sensor=True,
                         start_clearance=1.5 if mode == Mode.SOUND else 0.8).map(lambda s: s.to_dict())
    if c.level == "moving":
        from .moving import moving_scenes

        return moving_scenes()
    if c.level == "errors":
        from hypothesis import strategies as st

        return st.fixed_dictionaries({"scenario": scenarios(mode=Mode.SOUND, max_steps=c.max_steps).map(
            lambda s: s.to_dict()), "seed": st.integers(0, 2**31 - 1), "worst": st.booleans(),
            "odometry": st.booleans()})
    if c.level == "faults":
        from hypothesis import strategies as st

        from .faults import fault_schedules

        return st.fixed_dictionaries({
            "scenario": scenarios(mode=mode, max_steps=c.max_steps).map(lambda s: s.to_dict()),
            "policy": st.sampled_from(["memory", "paper"]),
            "faults": fault_schedules(c.max_steps - 1).map(lambda d: sorted([k, v] for k, v in d.items()))})
    return scenarios(mode=mode, max_steps=c.max_steps).map(lambda s: s.to_dict())


def _evaluate(c: Campaign, doc: dict) -> tuple[list[str], str | None]:
    """(violations, episode status) of one example document."""
    if c.level in ("filter", "degenerate"):
        from ..io.scene_file import scene_from_dict

        check = filter_property if c.level == "filter" else degenerate_property
        return check(scene_from_dict(doc)[0]), None
    if c.level == "moving":
        from .moving import moving_property

        violations, summary = moving_property(doc)
        return violations, summary["status"]
    from ..io.scenario import scenario_from_dict

    if c.level == "errors":
        from .properties import errors_property

        violations, summary = errors_property(scenario_from_dict(doc["scenario"]), doc["seed"], doc["worst"],
                                              odometry=doc.get("odometry", False))
        return violations, summary["status"]
    if c.level == "faults":
        from .faults import faults_property

        violations, summary = faults_property(scenario_from_dict(doc["scenario"]), dict(doc["faults"]), c.mode,
                                              doc["policy"])
        return violations, summary["status"]
    sc = scenario_from_dict(doc)
    if c.level == "step":
        return step_property(sc), None
    violations, summary = episode_property(sc)
    return violations, summary["status"]


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class _Violated(AssertionError):
    pass


def run_chunk(c: Campaign, index: int, n: int) -> dict:
    """One hypothesis run of ``n`` examples seeded with ``c.seed + index`` (runs in a worker)."""
    from hypothesis import HealthCheck, Phase, Verbosity, given, seed, settings
    from hypothesis.database import DirectoryBasedExampleDatabase

    out = Path(c.out)
    cx = out / "counterexamples"
    cx.mkdir(parents=True, exist_ok=True)
    latest = cx / f".latest-{c.key}-{index}.json"
    stats: dict = {"examples": 0, "generated": 0, "statuses": Counter(), "first_failure": None}
    t0 = time.time()
    phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink] if index == 0 else \
        [Phase.generate, Phase.shrink]

    @settings(max_examples=n, deadline=None, derandomize=False, print_blob=False, verbosity=Verbosity.quiet,
              database=DirectoryBasedExampleDatabase(str(out / "hypothesis-db" / c.key)), phases=phases,
              suppress_health_check=list(HealthCheck), report_multiple_bugs=False)
    @seed(c.seed + index)
    @given(_strategy(c))
    def prop(doc: dict) -> None:
        stats["examples"] += 1
        stats["generated"] += stats["first_failure"] is None
        try:
            violations, status = _evaluate(c, doc)
        except Exception as exc:  # a crash of the planner or a check is a finding too
            violations, status = [f"raised {type(exc).__name__}: {exc}"], "raised"
        if status is not None and stats["first_failure"] is None:
            stats["statuses"][status] += 1
        if violations:
            stats["first_failure"] = stats["first_failure"] or time.time()  # wall clock, before shrinking
            doc = dict(doc)
            if c.level == "faults":
                doc["description"] = f"faults counterexample ({c.mode} mode): {violations[0]}"
                doc["mode"] = str(c.mode)
            elif c.level not in ("filter", "degenerate"):
                doc["name"] = f"{c.level}-level counterexample ({c.mode} mode): {violations[0]}"
            else:
                doc["description"] = f"{c.level}-level counterexample: {violations[0]}"
            _atomic_write(latest, json.dumps(doc, indent=1))
            raise _Violated("; ".join(violations))

    failure = None
    try:
        prop()
    except Exception:  # _Violated, or hypothesis's Flaky when the failure did not reproduce
        if not latest.exists():
            raise
        text = latest.read_text()
        name = f"{c.key}-{hashlib.sha256(text.encode()).hexdigest()[:10]}.json"
        _atomic_write(cx / name, text)
        latest.unlink(missing_ok=True)
        failure = {"file": name, "text": text}
    return {"chunk": index, "examples": stats["examples"], "generated": stats["generated"], "failure": failure,
            "seconds": time.time() - t0, "first_failure": stats["first_failure"], "statuses": dict(stats["statuses"])}


def run_campaign(c: Campaign, *, workers: int = 1, scheduler: str | None = None, progress: bool = True
                 ) -> CampaignSummary:
    """Run campaign ``c`` on ``workers`` local processes, or on the Dask cluster at ``scheduler``."""
    from tqdm import tqdm

    out = Path(c.out)
    (out / "counterexamples").mkdir(parents=True, exist_ok=True)
    sizes = [min(c.chunk, c.examples - k) for k in range(0, c.examples, c.chunk)]
    t0 = time.time()
    results = []
    bar = tqdm(total=c.examples, unit="ex", desc=f"fuzz {c.key}", disable=not progress)
    log = open(out / "campaign.jsonl", "a")
    try:
        chunks = [(c, k, n) for k, n in enumerate(sizes)]
        for res in run_tasks(run_chunk, chunks, workers=workers, scheduler=scheduler):
            results.append(res)
            if res["failure"]:
                path = out / "counterexamples" / res["failure"]["file"]
                if not path.exists():
                    _atomic_write(path, res["failure"]["text"])
            log.write(json.dumps({k: v for k, v in res.items() if k != "failure"}
                                 | {"failure": res["failure"] and res["failure"]["file"], "campaign": asdict(c)})
                      + "\n")
            log.flush()
            os.fsync(log.fileno())
            bar.update(sizes[res["chunk"]])
            bar.set_postfix(failures=sum(1 for r in results if r["failure"]))
    finally:
        log.close()
        bar.close()
    statuses: Counter = Counter()
    for r in results:
        statuses.update(r["statuses"])
    failing = [r for r in results if r["failure"]]
    summary = CampaignSummary(c, sum(r["generated"] for r in results), sum(r["examples"] for r in results),
                              len(failing), tuple(sorted({r["failure"]["file"] for r in failing})), dict(statuses),
                              time.time() - t0, min((r["first_failure"] - t0 for r in failing), default=None))
    _atomic_write(out / f"summary-{c.key}.json", json.dumps(summary.to_dict(), indent=1))
    return summary
