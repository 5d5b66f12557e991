"""Per-cycle wall time of the sound mode on all 130 pairs of the paper's four worlds (2 processes; each process
first makes one filter call and loads the planner's compiled loops, so imports and loading compiled code are not
counted as a cycle).

    python3 examples/cycle_times.py
"""

import numpy as np


def one(suite: str, k: int) -> tuple[str, int, str, list[float]]:
    """One sound-mode episode: (world, pair, status, milliseconds of every cycle)."""
    from rawsafe.experiments.suites import build_suite
    from rawsafe.filter import LocalScene, safety_filter
    from rawsafe.planning import PlannerConfig, run_episode
    from rawsafe.planning.compiled import warm_up

    safety_filter(LocalScene.build([], goal=[5.0, 0.0]))   # imports and the compiled iteration, once per process
    warm_up()                                              # the planner's compiled loops, once per process
    start, goal = build_suite(suite).pairs[k]
    res = run_episode(build_suite(suite).world, start, goal, PlannerConfig())
    return suite, k, str(res.status), [sum(s.timings_ms.values()) for s in res.steps]


if __name__ == "__main__":
    from rawsafe.experiments.suites import SUITES, build_suite
    from rawsafe.parallel import run_tasks

    tasks = [(name, k) for name in SUITES for k in range(len(build_suite(name).pairs))]
    cycles, worst = [], []
    for suite, k, _, ms in run_tasks(one, tasks, workers=2):
        cycles += ms
        worst.append((max(ms), suite, k, int(np.argmax(ms))))
    a = np.array(cycles)
    print(f"{len(tasks)} episodes, {len(a)} cycles: median {np.median(a):.1f} ms, p95 {np.percentile(a, 95):.1f}, "
          f"p99 {np.percentile(a, 99):.1f}, max {a.max():.1f}; cycles over 100 ms: {(a > 100).sum()}")
    for ms, suite, k, cycle in sorted(worst)[-3:]:
        print(f"  slowest: {suite} pair {k}, cycle {cycle}: {ms:.0f} ms")
