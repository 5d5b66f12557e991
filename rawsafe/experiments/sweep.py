"""``rawsafe bench --sweep``: filter time against the number of obstacle points and the grid size N,
for both back-ends, measured in one run; writes a PNG and prints a Markdown table."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..filter import safety_filter
from ..filter.grid import FieldOfView
from .scenes import random_scene

POINTS = (20, 200, 1000, 10000, 100000)
GRIDS = ((0.5, 2.0), (0.2, 1.0), (0.1, 0.5))  # (dr m, dtheta deg): N = 610, 3025, 12050


def _time(scene, backend: str, repeats: int) -> float:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        safety_filter(scene, backend=backend)
        out.append(time.perf_counter() - t0)
    return float(np.median(out))


def sweep(repeats: int = 3, seed: int = 11, out: str | Path = "rawsafe-out/sweep.png") -> str:
    rows = []
    for n in POINTS:
        scene = random_scene(np.random.default_rng(seed + n), n)
        rows.append(("points", n, 3025, _time(scene, "reference", 1 if n >= 10000 else repeats),
                     _time(scene, "structured", repeats)))
    for dr, dth in GRIDS:
        fov = FieldOfView.from_degrees(5.0, dr, 60.0, dth)
        scene = random_scene(np.random.default_rng(seed), 200, fov=fov)
        rows.append(("grid", 200, len(scene.grid), _time(scene, "reference", repeats),
                     _time(scene, "structured", repeats)))
    _plot(rows, Path(out))
    lines = ["| sweep | obstacle points | grid N | reference ms | structured ms | ratio |",
             "|---|---:|---:|---:|---:|---:|"]
    for kind, n, N, ref, st in rows:
        lines.append(f"| {kind} | {n} | {N} | {ref * 1e3:.1f} | {st * 1e3:.1f} | {st / ref:.3f} |")
    return "\n".join(lines) + f"\n(figure: {out})"


def _plot(rows: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=120)
    for ax, kind, xi, label in ((axes[0], "points", 1, "obstacle points (N = 3025)"),
                                (axes[1], "grid", 2, "grid points N (200 obstacle points)")):
        sel = [r for r in rows if r[0] == kind]
        x = [r[xi] for r in sel]
        ax.loglog(x, [r[3] * 1e3 for r in sel], "o-", label="reference (cvxpy + Clarabel)")
        ax.loglog(x, [r[4] * 1e3 for r in sel], "s-", label="structured (6x6 Newton)")
        ax.axhline(98.36, color="gray", ls=":", label="paper, per step (MATLAB/CVX)")
        ax.set_xlabel(label)
        ax.set_ylabel("median solve time [ms]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle("RAW safety filter: time per solve", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
