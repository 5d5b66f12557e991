"""``rawsafe reproduce``: the paper's §V experiments, resumable, in parallel, with tables and figures.

Per start–goal pair of each suite (``rawsafe.experiments.suites``) these tasks run on worker processes
(a fresh one per OMPL task: OMPL's seed can be set once per process):

* ``episode``: one episode per planner (mode and policy, e.g. sound with the memory policy; the
  ground truth judges collisions);
* ``ompl``: ``RRT_RUNS`` RRT runs and the Informed RRT* upper bound on the optimum;
* ``bound``: the visibility-graph lower bound (computed in the parent, one graph per world).

Every finished task is appended to ``OUT/results.jsonl`` and fsync'ed, so a killed run
continues where it stopped and recomputes nothing.  ``report`` turns the file into
``OUT/<suite>.csv``, ``OUT/results.md`` and the PNG figures.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.footprint import Footprint
from ..errors import InvalidArgument
from .suites import SUITES, Suite, build_suite

RRT_RUNS = 10
STAGES = ("sensing", "features", "sdp", "monitor", "policy", "path", "delta_t")
UPPER_BOUND_ITERATIONS = 2_000
#: The paper's largest RAW / optimum ratio per world (§V), printed beside ours.
PAPER_MAX_RATIO = {"convex": 1.24, "arbitrary": 1.19, "corridors": 1.17, "circles": 1.15}
#: The planners run by default: every mode with the memory policy.
DEFAULT_PLANNERS = (("sound", "memory"), ("paper", "memory"), ("awgs", "memory"))


def planner_set(modes: str = "sound,paper,awgs", policy: str = "memory") -> tuple[tuple[str, str], ...]:
    """(mode, policy) of each planner: ("sound,paper", "memory") -> (("sound", "memory"), ("paper", "memory"))."""
    from ..modes import Mode
    from ..planning.config import PolicyKind

    try:
        kind = PolicyKind(policy).value
    except ValueError:
        raise InvalidArgument("policy", f"must be one of memory, paper, got {policy!r}") from None
    chosen = tuple(dict.fromkeys(Mode.parse(m.strip(), "modes").value for m in modes.split(",") if m.strip()))
    if not chosen:
        raise InvalidArgument("modes", f"{modes!r} names no mode")
    return tuple((m, kind) for m in chosen)


@dataclass(frozen=True)
class Budget:
    """How much of each suite to run: all pairs at the paper's budgets, or the ``--quick`` subset."""

    name: str = "full"
    pairs: int | None = None
    rrt_runs: int = RRT_RUNS
    rrt_iterations: int | None = None
    upper_iterations: int = UPPER_BOUND_ITERATIONS


QUICK = Budget(name="quick", pairs=1, rrt_runs=2, rrt_iterations=2_000, upper_iterations=200)


def task_keys(suites: Iterable[str], budget: Budget, planners=DEFAULT_PLANNERS) -> list[tuple]:
    """(suite, pair, task, mode, policy) of every task; mode and policy are "" for the baselines."""
    keys = []
    for name in suites:
        n = len(build_suite(name).pairs) if budget.pairs is None else budget.pairs
        for k in range(n):
            keys += [(name, k, "ompl", "", ""), (name, k, "bound", "", "")]
            keys += [(name, k, "episode", mode, policy) for mode, policy in planners]
    return keys


def _key(row: dict) -> tuple:
    return row["suite"], row["pair"], row["task"], row.get("mode", ""), row.get("policy", "")


def run(suites: Iterable[str], out: str | Path, *, workers: int = 2, budget: Budget = Budget(),
        planners=DEFAULT_PLANNERS, scheduler: str | None = None, progress: bool = True) -> Path:
    """Run every missing task of ``suites`` into ``out`` (local processes, or the Dask cluster at
    ``scheduler``) and write the report; returns the results file."""
    from tqdm import tqdm

    from ..parallel import run_tasks

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store = out / "results.jsonl"
    rows = load(store)
    _end_cut_line(store)
    other = {r.get("budget", "full") for r in rows} - {budget.name}
    if other:
        raise InvalidArgument("out", f"{out} holds {', '.join(sorted(other))} results; a {budget.name} run needs "
                              "another folder")
    done = {_key(r) for r in rows}
    todo = [key for key in task_keys(suites, budget, planners) if key not in done]
    # The longest tasks first keeps both cores busy to the end.
    todo.sort(key=lambda k: (k[2] != "ompl", -SUITES.index(k[0]), k[1]))
    with tqdm(total=len(todo), desc="reproduce", unit="task", disable=not progress) as bar:
        for key in [k for k in todo if k[2] == "bound"]:
            _append(store, {**_bound_task(*key[:2]), "budget": budget.name})
            bar.update()
        quiet = {} if scheduler else {"initializer": _quiet_worker, "initargs": (str(out / "worker.log"),)}
        # OMPL's seed can be set once per process: a fresh process per OMPL task, reused ones for episodes.
        for task, fresh in (("ompl", {"max_tasks_per_child": 1}), ("episode", {})):
            group = [(*k, budget) for k in todo if k[2] == task]
            for row in run_tasks(_pool_task, group, workers=workers, scheduler=scheduler,
                                 **quiet, **({} if scheduler else fresh)):
                _append(store, row)
                bar.update()
    report(out)
    return store


def load(store: Path) -> list[dict]:
    """Every complete record of a results file (a line cut by a kill is ignored)."""
    if not store.exists():
        return []
    rows = []
    for line in store.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


def _end_cut_line(store: Path) -> None:
    """Close a line cut by a kill, so the next record starts on its own line instead of joining it."""
    if store.exists() and store.stat().st_size:
        with store.open("rb+") as f:
            f.seek(-1, os.SEEK_END)
            if f.read(1) != b"\n":
                f.write(b"\n")


def _append(store: Path, row: dict) -> None:
    with store.open("a") as f:
        f.write(json.dumps(row) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _quiet_worker(log: str) -> None:
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
    os.dup2(fd, 2)  # OMPL and nanobind write to stderr; keep the progress bar readable


_GRAPHS: dict = {}


def _bound_task(name: str, k: int) -> dict:
    from ..planning.policy import GOAL_REACHED_M
    from .visibility import VisibilityGraph

    suite = build_suite(name)
    if name not in _GRAPHS:
        _GRAPHS[name] = VisibilityGraph(suite.world, Footprint.square(1.0).inradius)
    start, goal = suite.pairs[k]
    # A path ending within the goal tolerance extends by at most that much to the goal (the pairs keep
    # the goal's disc free of grown obstacles), so the bound to the goal minus the tolerance holds.
    lower = max(0.0, _GRAPHS[name].shortest(start.position, goal) - GOAL_REACHED_M)
    return {"suite": name, "pair": k, "task": "bound", "lower": lower}


def _pool_task(name: str, k: int, task: str, mode: str, policy: str, budget: Budget) -> dict:
    suite = build_suite(name)
    start, goal = suite.pairs[k]
    row = {"suite": name, "pair": k, "task": task, "budget": budget.name}
    if task == "episode":
        row.update(mode=mode, policy=policy, **_episode(suite, k, mode, policy))
    else:
        from .baselines import optimum_upper_bound, rrt_runs, set_seed

        set_seed(1 + 1000 * SUITES.index(name) + k)
        fp = Footprint.square(1.0)
        iters = budget.rrt_iterations or suite.rrt_iterations
        row["rrt"] = [r.to_dict() for r in rrt_runs(suite.world, fp, start, goal, runs=budget.rrt_runs,
                                                    iterations=iters)]
        row["upper"] = optimum_upper_bound(suite.world, fp, start, goal, iterations=budget.upper_iterations).to_dict()
    return row


def _episode(suite: Suite, k: int, mode: str, policy: str) -> dict:
    from ..planning import PlannerConfig, run_episode

    start, goal = suite.pairs[k]
    res = run_episode(suite.world, start, goal, PlannerConfig(mode=mode, policy=policy))
    stages: dict[str, list[float]] = {}
    for s in res.steps:
        for stage, ms in s.timings_ms.items():
            stages.setdefault(stage, []).append(ms)
    return {**res.summary(), "stage_ms_mean": {s: float(np.mean(v)) for s, v in stages.items()},
            "step_ms": [sum(s.timings_ms.values()) for s in res.steps],
            "trajectory": [list(p.as_tuple()) for p in res.trajectory],
            "ellipses": [s.ellipse for s in res.steps[::4] if s.ellipse is not None],
            "fov_poses": [list(s.pose) for s in res.steps[::4]]}


# --------------------------------------------------------------------------- report


def _planners_in(rows: list[dict]) -> list[tuple[str, str]]:
    found = {(r["mode"], r["policy"]) for r in rows if r["task"] == "episode"}
    known = [p for p in DEFAULT_PLANNERS + (("paper", "paper"), ("awgs", "paper")) if p in found]
    return known + sorted(found - set(known))


def _label(planner: tuple[str, str]) -> str:
    return f"{planner[0]} ({planner[1]} policy)"


def pair_table(rows: list[dict], name: str) -> list[dict]:
    """One line per pair and planner: status, length and its ratio to the optimum bounds, the RRT lengths
    (m), time per step (ms)."""
    by: dict[int, dict] = {}
    for r in rows:
        if r["suite"] == name and r["task"] in ("ompl", "bound", "episode"):
            key = "episode:" + "/".join((r["mode"], r["policy"])) if r["task"] == "episode" else r["task"]
            by.setdefault(r["pair"], {})[key] = r
    table = []
    for k in sorted(by):
        t = by[k]
        if "ompl" not in t or "bound" not in t:
            continue
        rrt = [x["length"] for x in t["ompl"]["rrt"] if x["solved"]]
        upper_runs = [t["ompl"]["upper"]["length"]] if t["ompl"]["upper"]["solved"] else []
        upper = min(upper_runs + rrt) if upper_runs or rrt else math.nan
        lower = t["bound"]["lower"]
        for key in sorted(x for x in t if x.startswith("episode:")):
            e = t[key]
            reached = e["status"] == "reached"
            L = e["path_length_m"] if reached else math.nan
            table.append({
                "pair": k, "mode": e["mode"], "policy": e["policy"], "status": e["status"], "reason": e["reason"],
                "length": L, "optimum_lower": lower, "optimum_upper": upper,
                "over_lower": L / lower if lower > 0 else math.nan, "over_upper": L / upper,
                "rrt_mean": float(np.mean(rrt)) if rrt else math.nan, "rrt_min": min(rrt) if rrt else math.nan,
                "rrt_solved": f"{len(rrt)}/{len(t['ompl']['rrt'])}", "steps": e["steps"],
                "step_ms_mean": e["step_ms_mean"], "step_ms_sd": e["step_ms_sd"],
                **{f"{st}_ms": v for st, v in e["stage_ms_mean"].items()}})
    return table


def report(out: str | Path) -> Path:
    """Write ``<suite>.csv``, ``results.md`` and the figures from ``results.jsonl``; returns the Markdown file."""
    import csv
    from collections import Counter

    out = Path(out)
    rows = load(out / "results.jsonl")
    planners = _planners_in(rows)
    lines = ["| world | planner | reached | collided | stopped-safe | oscillation | step limit | length / optimum "
             "upper bound, max (median) | vs lower bound | paper max | shorter than mean RRT / Min-RRT | "
             "ms per step |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    stages = ["| world | planner | " + " | ".join(STAGES) + " |", "|---|---|" + "---|" * len(STAGES)]
    reasons: dict[tuple, Counter] = {}
    for name in SUITES:
        table = pair_table(rows, name)
        if not table:
            continue
        with (out / f"{name}.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in table for k in r)), restval="")
            w.writeheader()
            w.writerows(table)
        for planner in planners:
            mine = [r for r in table if (r["mode"], r["policy"]) == planner]
            if not mine:
                continue
            ok = [r for r in mine if r["status"] == "reached"]
            count = Counter(r["status"] for r in mine)
            episodes = [r for r in rows if r["suite"] == name and r["task"] == "episode"
                        and (r["mode"], r["policy"]) == planner]
            steps = [ms for r in episodes for ms in r["step_ms"]]
            lines.append(
                f"| {name} | {_label(planner)} | {len(ok)}/{len(mine)} | {count['collided']} | "
                f"{count['stopped-safe']} | {count['oscillation']} | {count['step-limit']} | "
                f"{_max_median(r['over_upper'] for r in ok)} | {_max_median(r['over_lower'] for r in ok)} | "
                f"{PAPER_MAX_RATIO[name]} | {sum(r['length'] < r['rrt_mean'] for r in ok)} / "
                f"{sum(r['length'] < r['rrt_min'] for r in ok)} of {len(ok)} | "
                f"{np.mean(steps):.1f} ± {np.std(steps):.1f} |")
            n = sum(r["steps"] for r in episodes)
            stages.append(f"| {name} | {_label(planner)} | " + " | ".join(
                f"{sum(r['stage_ms_mean'].get(st, 0.0) * r['steps'] for r in episodes) / max(n, 1):.1f}"
                for st in STAGES) + " |")
            for r in mine:
                if r["status"] != "reached":
                    reasons.setdefault(planner, Counter())[f"{r['status']}: {_short(r['reason'])}"] += 1
        _plot_lengths(table, planners, name, out / f"{name}_lengths.png")
        _plot_samples(rows, planners[0] if planners else None, name, out / f"{name}_trajectories.png")
    why = ["| planner | how an episode ended without reaching the goal | episodes |", "|---|---|---|"]
    for planner, counter in reasons.items():
        why += [f"| {_label(planner)} | {reason} | {n} |" for reason, n in counter.most_common()]
    md = out / "results.md"
    md.write_text("\n".join(lines + ["", "Episodes that did not reach the goal:", ""] + why
                            + ["", "Time per step by stage (ms, mean over all steps):", ""] + stages) + "\n")
    return md


def _short(reason: str, width: int = 90) -> str:
    """A stop reason's first clause ("SolverFailed: no back-end returned a certified ellipse"), at most
    ``width`` characters, its measured Delta-T left out so that one rule's stops count together: the
    back-end attempts that follow, and the numbers, are in the CSV."""
    head = re.sub(r"^Delta-T = \S+ s is below", "Delta-T is below", ": ".join(reason.split(": ")[:2]))
    return head if len(head) <= width else head[:width - 1] + "…"


def _max_median(values) -> str:
    v = [x for x in values if np.isfinite(x)]
    return f"{max(v):.2f} ({np.median(v):.2f})" if v else "–"


def _plot_lengths(table: list[dict], planners: list[tuple[str, str]], name: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pairs = sorted({r["pair"] for r in table}, key=lambda k: np.nan_to_num(
        next(r["rrt_mean"] for r in table if r["pair"] == k), nan=np.inf))
    first = {r["pair"]: r for r in table}
    x = np.arange(1, len(pairs) + 1)
    fig, ax = plt.subplots(figsize=(8, 4), dpi=120)
    ax.fill_between(x, [first[k]["optimum_lower"] for k in pairs], [first[k]["optimum_upper"] for k in pairs],
                    color="#2ca02c", alpha=0.35, label="optimum (lower–upper bound)")
    ax.plot(x, [first[k]["rrt_mean"] for k in pairs], "s-", label="mean RRT", color="#9467bd", lw=1)
    ax.plot(x, [first[k]["rrt_min"] for k in pairs], "^-", label="Min-RRT", color="#ff7f0e", lw=1)
    for planner, colour in zip(planners, ("#d62728", "#1f77b4", "#7f7f7f", "#8c564b", "#e377c2"), strict=False):
        lengths = {r["pair"]: r["length"] for r in table if (r["mode"], r["policy"]) == planner}
        ax.plot(x, [lengths.get(k, np.nan) for k in pairs], "o-", label=_label(planner), color=colour, ms=3)
    ax.set_xlabel("start–goal pair (sorted by mean RRT length); gaps: the goal was not reached")
    ax.set_ylabel("path length [m]")
    ax.set_title(f"{name}: trajectory lengths", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _plot_samples(rows: list[dict], planner: tuple[str, str] | None, name: str, path: Path, samples: int = 2) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..filter.grid import FieldOfView
    from ..viz import draw_cycle, draw_world

    suite = build_suite(name)
    picked = sorted((r for r in rows if r["suite"] == name and r["task"] == "episode"
                     and (r["mode"], r["policy"]) == planner), key=lambda r: r["pair"])[:samples]
    fig, ax = plt.subplots(figsize=(7, 7), dpi=120)
    draw_world(ax, suite.world)
    for e, colour in zip(picked, ("#1f77b4", "#d62728", "#2ca02c"), strict=False):
        for ell in e["ellipses"]:
            draw_cycle(ax, ell, None, None, colour, ellipse_alpha=0.5, fov_alpha=0.0)
        for pose in e["fov_poses"]:
            draw_cycle(ax, None, pose, FieldOfView(), colour, ellipse_alpha=0.0, fov_alpha=0.08)
        xy = np.array(e["trajectory"])[:, :2]
        ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.8,
                label=f"pair {e['pair']}: {e['status']}, {e['path_length_m']:.1f} m")
        ax.plot(*xy[0], "o", color=colour, ms=7)
        ax.plot(*suite.pairs[e["pair"]][1], "*", color=colour, ms=14)
    x0, y0, x1, y1 = suite.world.bounds
    ax.set_xlim(x0 - 1, x1 + 1)
    ax.set_ylim(y0 - 1, y1 + 1)
    ax.set_aspect("equal")
    who = _label(planner) if planner else ""
    ax.set_title(f"{name}: sample trajectories of {who}, ellipses (every 4th step) and FOV", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
