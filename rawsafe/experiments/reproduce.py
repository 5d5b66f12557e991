"""``rawsafe reproduce``: the paper's §V experiments, resumable, in parallel, with tables and figures.

Per start–goal pair of each suite (``rawsafe.suites``) three tasks run, each in a fresh
process (OMPL's seed can be set once per process):

* ``planners``: a RAW episode and an AWGS episode (ground truth judges collisions);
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
from collections.abc import Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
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


@dataclass(frozen=True)
class Budget:
    """How much of each suite to run: all pairs at the paper's budgets, or the ``--quick`` subset."""

    name: str = "full"
    pairs: int | None = None
    rrt_runs: int = RRT_RUNS
    rrt_iterations: int | None = None
    upper_iterations: int = UPPER_BOUND_ITERATIONS


QUICK = Budget(name="quick", pairs=1, rrt_runs=2, rrt_iterations=2_000, upper_iterations=200)


def task_keys(suites: Iterable[str], budget: Budget) -> list[tuple[str, int, str]]:
    keys = []
    for name in suites:
        n = len(build_suite(name).pairs) if budget.pairs is None else budget.pairs
        keys += [(name, k, task) for k in range(n) for task in ("planners", "ompl", "bound")]
    return keys


def run(suites: Iterable[str], out: str | Path, *, workers: int = 2, budget: Budget = Budget(),
        progress: bool = True) -> Path:
    """Run every missing task of ``suites`` into ``out`` and write the report; returns the results file."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store = out / "results.jsonl"
    rows = load(store)
    other = {r.get("budget", "full") for r in rows} - {budget.name}
    if other:
        raise InvalidArgument("out", f"{out} holds {', '.join(sorted(other))} results; a {budget.name} run needs "
                              "another folder")
    done = {(r["suite"], r["pair"], r["task"]) for r in rows}
    todo = [key for key in task_keys(suites, budget) if key not in done]
    # The longest tasks first keeps both cores busy to the end.
    todo.sort(key=lambda k: (k[2] != "ompl", -SUITES.index(k[0]), k[1]))
    with tqdm(total=len(todo), desc="reproduce", unit="task", disable=not progress) as bar:
        for key in [k for k in todo if k[2] == "bound"]:
            _append(store, {**_bound_task(*key[:2]), "budget": budget.name})
            bar.update()
        pool_tasks = [k for k in todo if k[2] != "bound"]
        if pool_tasks:
            ctx = get_context("spawn")
            with ProcessPoolExecutor(max_workers=max(1, workers), mp_context=ctx, max_tasks_per_child=1,
                                     initializer=_quiet_worker, initargs=(str(out / "worker.log"),)) as pool:
                pending = {pool.submit(_pool_task, *k, budget) for k in pool_tasks}
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for f in finished:
                        _append(store, f.result())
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


def _pool_task(name: str, k: int, task: str, budget: Budget) -> dict:
    suite = build_suite(name)
    start, goal = suite.pairs[k]
    row = {"suite": name, "pair": k, "task": task, "budget": budget.name}
    if task == "planners":
        row.update(_planners(suite, k))
    else:
        from .baselines import optimum_upper_bound, rrt_runs, set_seed

        set_seed(1 + 1000 * SUITES.index(name) + k)
        fp = Footprint.square(1.0)
        iters = budget.rrt_iterations or suite.rrt_iterations
        row["rrt"] = [r.to_dict() for r in rrt_runs(suite.world, fp, start, goal, runs=budget.rrt_runs,
                                                    iterations=iters)]
        row["upper"] = optimum_upper_bound(suite.world, fp, start, goal, iterations=budget.upper_iterations).to_dict()
    return row


def _planners(suite: Suite, k: int) -> dict:
    from ..planning import PlannerConfig, run_episode

    start, goal = suite.pairs[k]
    row = {}
    for mode in ("raw", "awgs"):
        res = run_episode(suite.world, start, goal, PlannerConfig(mode=mode))
        stages: dict[str, list[float]] = {}
        for s in res.steps:
            for stage, ms in s.timings_ms.items():
                stages.setdefault(stage, []).append(ms)
        row[mode] = {**res.summary(), "stage_ms_mean": {s: float(np.mean(v)) for s, v in stages.items()},
                     "step_ms": [sum(s.timings_ms.values()) for s in res.steps],
                     "trajectory": [list(p.as_tuple()) for p in res.trajectory],
                     "ellipses": [s.ellipse for s in res.steps[::4] if s.ellipse is not None],
                     "fov_poses": [list(s.pose) for s in res.steps[::4]]}
    return row


# --------------------------------------------------------------------------- report


def pair_table(rows: list[dict], name: str) -> list[dict]:
    """One line per pair with every metric of issue §3 (lengths in m, times in ms)."""
    by = {}
    for r in rows:
        if r["suite"] == name:
            by.setdefault(r["pair"], {})[r["task"]] = r
    table = []
    for k in sorted(by):
        t = by[k]
        if set(t) != {"planners", "ompl", "bound"}:
            continue
        raw, awgs = t["planners"]["raw"], t["planners"]["awgs"]
        rrt = [x["length"] for x in t["ompl"]["rrt"] if x["solved"]]
        upper_runs = [t["ompl"]["upper"]["length"]] if t["ompl"]["upper"]["solved"] else []
        upper = min(upper_runs + rrt) if upper_runs or rrt else math.nan
        lower = t["bound"]["lower"]
        reached = raw["status"] == "reached"
        L = raw["path_length_m"] if reached else math.nan
        table.append({
            "pair": k, "raw_status": raw["status"], "raw_length": L,
            "optimum_lower": lower, "optimum_upper": upper,
            "raw_over_lower": L / lower if lower > 0 else math.nan, "raw_over_upper": L / upper,
            "rrt_mean": float(np.mean(rrt)) if rrt else math.nan, "rrt_min": min(rrt) if rrt else math.nan,
            "rrt_solved": f"{len(rrt)}/{len(t['ompl']['rrt'])}",
            "awgs_status": awgs["status"],
            "awgs_length": awgs["path_length_m"] if awgs["status"] == "reached" else math.nan,
            "raw_collided": raw["status"] == "collided", "awgs_collided": awgs["status"] == "collided",
            "raw_step_ms_mean": raw["step_ms_mean"], "raw_step_ms_sd": raw["step_ms_sd"],
            **{f"raw_{s}_ms": v for s, v in raw["stage_ms_mean"].items()},
        })
    return table


def report(out: str | Path) -> Path:
    """Write ``<suite>.csv``, ``results.md`` and the figures from ``results.jsonl``; returns the Markdown file."""
    import csv

    out = Path(out)
    rows = load(out / "results.jsonl")
    lines = ["| world | pairs | RAW reached | RAW/opt max (median), vs lower bound | RAW/opt max (median), vs upper "
             "bound | paper max RAW/opt | RAW < mean RRT | RAW < Min-RRT | RRT runs solved | AWGS reached | "
             "collisions RAW / AWGS | RAW ms per step |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    stages = ["| world | " + " | ".join(STAGES) + " |", "|---|" + "---|" * len(STAGES)]
    for name in SUITES:
        table = pair_table(rows, name)
        if not table:
            continue
        with (out / f"{name}.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in table for k in r)), restval="")
            w.writeheader()
            w.writerows(table)
        ok = [r for r in table if r["raw_status"] == "reached"]
        planners = [r for r in rows if r["suite"] == name and r["task"] == "planners"]
        steps = [ms for r in planners for ms in r["raw"]["step_ms"]]
        solved = [x["solved"] for r in rows if r["suite"] == name and r["task"] == "ompl" for x in r["rrt"]]
        lines.append(
            f"| {name} | {len(table)} | {len(ok)}/{len(table)} | {_max_median(r['raw_over_lower'] for r in ok)} | "
            f"{_max_median(r['raw_over_upper'] for r in ok)} | {PAPER_MAX_RATIO[name]} | "
            f"{sum(r['raw_length'] < r['rrt_mean'] for r in ok)}/{len(ok)} | "
            f"{sum(r['raw_length'] < r['rrt_min'] for r in ok)}/{len(ok)} | {sum(solved)}/{len(solved)} | "
            f"{sum(r['awgs_status'] == 'reached' for r in table)}/{len(table)} | "
            f"{sum(r['raw_collided'] for r in table)} / {sum(r['awgs_collided'] for r in table)} | "
            f"{np.mean(steps):.1f} ± {np.std(steps):.1f} |")
        n = sum(r["raw"]["steps"] for r in planners)
        stages.append(f"| {name} | " + " | ".join(
            f"{sum(r['raw']['stage_ms_mean'].get(st, 0.0) * r['raw']['steps'] for r in planners) / max(n, 1):.1f}"
            for st in STAGES) + " |")
        _plot_lengths(table, name, out / f"{name}_lengths.png")
        _plot_samples(rows, name, out / f"{name}_trajectories.png")
    md = out / "results.md"
    md.write_text("\n".join(lines + ["", "RAW time per step by stage (ms, mean over all steps):", ""] + stages) + "\n")
    return md


def _max_median(values) -> str:
    v = [x for x in values if np.isfinite(x)]
    return f"{max(v):.2f} ({np.median(v):.2f})" if v else "–"


def _plot_lengths(table: list[dict], name: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = sorted(table, key=lambda r: (np.nan_to_num(r["rrt_mean"], nan=np.inf)))
    x = np.arange(1, len(t) + 1)
    fig, ax = plt.subplots(figsize=(8, 4), dpi=120)
    ax.plot(x, [r["rrt_mean"] for r in t], "s-", label="mean RRT", color="#9467bd")
    ax.plot(x, [r["rrt_min"] for r in t], "^-", label="Min-RRT", color="#ff7f0e")
    ax.plot(x, [r["raw_length"] for r in t], "o-", label="RAW", color="#d62728")
    ax.fill_between(x, [r["optimum_lower"] for r in t], [r["optimum_upper"] for r in t], color="#2ca02c",
                    alpha=0.35, label="optimum (lower–upper bound)")
    ax.set_xlabel("start–goal pair (sorted by mean RRT length)")
    ax.set_ylabel("path length [m]")
    ax.set_title(f"{name}: trajectory lengths", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _plot_samples(rows: list[dict], name: str, path: Path, samples: int = 2) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..filter.grid import FieldOfView
    from ..viz import draw_cycle, draw_world

    suite = build_suite(name)
    picked = sorted((r for r in rows if r["suite"] == name and r["task"] == "planners"),
                    key=lambda r: r["pair"])[:samples]
    fig, ax = plt.subplots(figsize=(7, 7), dpi=120)
    draw_world(ax, suite.world)
    for r, colour in zip(picked, ("#1f77b4", "#d62728", "#2ca02c"), strict=False):
        raw = r["raw"]
        for e in raw["ellipses"]:
            draw_cycle(ax, e, None, None, colour, ellipse_alpha=0.5, fov_alpha=0.0)
        for pose in raw["fov_poses"]:
            draw_cycle(ax, None, pose, FieldOfView(), colour, ellipse_alpha=0.0, fov_alpha=0.08)
        xy = np.array(raw["trajectory"])[:, :2]
        ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.8,
                label=f"pair {r['pair']}: {raw['status']}, {raw['path_length_m']:.1f} m")
        ax.plot(*xy[0], "o", color=colour, ms=7)
        ax.plot(*suite.pairs[r["pair"]][1], "*", color=colour, ms=14)
    x0, y0, x1, y1 = suite.world.bounds
    ax.set_xlim(x0 - 1, x1 + 1)
    ax.set_ylim(y0 - 1, y1 + 1)
    ax.set_aspect("equal")
    ax.set_title(f"{name}: sample RAW trajectories, ellipses (every 4th step) and FOV", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
