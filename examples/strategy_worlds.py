"""Draw eight worlds from ``rawsafe.strategies.scenarios`` (the worlds the property campaigns run in).

    python examples/strategy_worlds.py [OUT.png]

A hypothesis strategy is also a plain generator of test inputs for another project's planner:
``@given(scenarios())`` hands the test a replayable scenario (world, start, goal, parameters).
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from hypothesis import HealthCheck, given, seed, settings  # noqa: E402

from rawsafe.testing.strategies import scenarios  # noqa: E402
from rawsafe.viz import draw_world  # noqa: E402


def main(out: str = "strategy_worlds.png") -> None:
    drawn = []

    @seed(3)
    @settings(max_examples=8, database=None, deadline=None, suppress_health_check=list(HealthCheck))
    @given(scenarios())
    def collect(sc):
        drawn.append(sc)

    collect()
    fig, axes = plt.subplots(2, 4, figsize=(16, 8))
    for ax, sc in zip(axes.ravel(), drawn[-8:], strict=False):
        draw_world(ax, sc.world)
        ax.plot(*sc.start.position, "bo", label="start (1.5 m free disc)")
        ax.plot(*sc.goal, "g*", ms=12, label="goal")
        ax.set_aspect("equal")
        ax.set_title(f"{len(sc.world.obstacles)} obstacle pieces", fontsize=9)
    axes[0, 0].legend(loc="lower left", fontsize=7)
    fig.suptitle("rawsafe.strategies.scenarios(): eight draws (seed 3)")
    fig.tight_layout()
    fig.savefig(out, dpi=70)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
