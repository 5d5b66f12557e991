"""Figures (matplotlib, imported lazily, Agg backend: works headless)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from .core.footprint import Pose
from .filter import FilterResult, LocalScene


def plot_filter(scene: LocalScene, result: FilterResult, path: str | Path, *, title: str = "") -> Path:
    """PNG of one filter solve: levels -1/0/1 of f, obstacles, feasible and filtered grid points, body."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = result.ellipse
    fig, ax = plt.subplots(figsize=(7, 6), dpi=120)
    g = scene.grid
    ax.scatter(g[~result.feasible, 0], g[~result.feasible, 1], s=2, c="#d9a6a6", label="filtered (lambda >= 1)")
    ax.scatter(g[result.feasible, 0], g[result.feasible, 1], s=2, c="#6aa84f", label="feasible waypoints")
    for level, style, color in ((-1.0, "--", "#1f4e79"), (0.0, "-", "#1f4e79"), (1.0, ":", "#7f7f7f")):
        b = e.boundary(level)
        if len(b):
            ax.plot(b[:, 0], b[:, 1], style, color=color, lw=1.4, label=f"f = {level:g}")
    if len(scene.obstacles):
        ax.scatter(scene.obstacles[:, 0], scene.obstacles[:, 1], s=9, c="k", marker="x", label="obstacle points")
    body = np.vstack([scene.footprint.at(Pose(0, 0, 0))] * 1)
    ax.fill(body[:, 0], body[:, 1], color="#f1c232", alpha=0.8, label="body")
    goal = scene.goal
    span = max(6.0, float(np.abs(g).max()) * 1.25)
    if np.abs(goal).max() <= span:
        ax.plot(*goal, marker="*", ms=14, c="#cc0000", ls="", label="goal")
    else:
        d = goal / np.linalg.norm(goal) * span * 0.85
        ax.annotate("goal", xy=d, xytext=d * 0.8, arrowprops={"arrowstyle": "->", "color": "#cc0000"},
                    color="#cc0000")
    ax.set_xlim(-span * 0.45, span)
    ax.set_ylim(-span * 0.8, span * 0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (robot frame)")
    ax.set_ylabel("y [m]")
    rep = result.report
    ax.set_title(title or f"RAW safety filter: {result.n_feasible}/{len(g)} feasible, {rep.solver.split('(')[0]} "
                          f"{rep.status}, {rep.seconds * 1e3:.0f} ms", fontsize=10)
    ax.legend(loc="lower left", fontsize=7, markerscale=2)
    ax.grid(alpha=0.3)
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def plot_episode(world, result, path: str | Path, *, goal=None, fov=None, footprint=None, cycles: int = 6,
                 title: str = "") -> Path:
    """PNG of an episode: obstacles, the cells known free at the end (when the episode kept a known-free
    map), the trajectory, and at ``cycles`` evenly spaced planning cycles the 0-level ellipse, the FOV wedge
    and the body (``footprint``); where the episode did not reach the goal, its last pose and the reason.
    Every element has a legend entry."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(10.5, 6), dpi=120)
    x0, y0, x1, y1 = world.bounds
    handles = [Patch(facecolor="#555555", edgecolor="k", label="obstacle")]
    known = getattr(result, "known_free", None)
    if known is not None:
        from matplotlib.colors import ListedColormap

        rows, cols = np.nonzero(known.known.any(axis=1))[0], np.nonzero(known.known.any(axis=0))[0]
        if len(rows):       # only the known cells' box: the grid spans the start +- 150 m
            cells = known.known[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
            gx, gy = known.origin + known.cell * np.array([rows[0], cols[0]])
            extent = (gx, gx + known.cell * cells.shape[0], gy, gy + known.cell * cells.shape[1])
            ax.imshow(np.where(cells.T, 1.0, np.nan), origin="lower", extent=extent, interpolation="nearest",
                      cmap=ListedColormap(["#b7e4c7"]), alpha=0.8, zorder=0)
        handles.append(Patch(facecolor="#b7e4c7", label="known free at the end"))
    draw_world(ax, world)
    drawn = _spaced(len(result.steps), cycles)
    for k in drawn:
        s = result.steps[k]
        draw_cycle(ax, s.ellipse, s.pose, fov, "#1f77b4", ellipse_alpha=0.7, fov_alpha=0.10)
        if footprint is not None:
            from .core.footprint import Pose

            body = footprint.at(Pose(*s.pose))
            ax.fill(body[:, 0], body[:, 1], facecolor="none", edgecolor="#7b3294", lw=1.0, zorder=4)
    which = f"{len(drawn)} of {len(result.steps)} cycles"
    if any(result.steps[k].ellipse is not None for k in drawn):
        handles.append(plt.Line2D([], [], color="#1f77b4", lw=0.8, label=f"ellipse {{f <= 0}} ({which})"))
    if fov is not None and drawn:
        handles.append(Patch(facecolor="#f1c232", alpha=0.3, label=f"field of view ({which})"))
    if footprint is not None and drawn:
        handles.append(Patch(facecolor="none", edgecolor="#7b3294", label=f"body ({which})"))
    xy = [(p.x, p.y) for p in result.trajectory]
    handles += ax.plot(*zip(*xy, strict=True), "-", color="#cc0000", lw=1.6, label="trajectory")
    handles += ax.plot(*xy[0], "go", ms=8, label="start")
    if goal is not None:
        handles += ax.plot(goal[0], goal[1], "*", color="#cc0000", ms=14, label="goal")
    if result.collision_pose is not None:
        handles += ax.plot(result.collision_pose.x, result.collision_pose.y, "kX", ms=12, label="collision")
    elif str(result.status) != "reached":
        reason = textwrap.shorten(result.reason, 120, placeholder="…")
        handles += ax.plot(*xy[-1], "s", color="#e66101", ms=9,
                           label=textwrap.fill(f"{result.status}: {reason}", 38))
    ax.set_xlim(x0 - 1, x1 + 1)
    ax.set_ylim(y0 - 1, y1 + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or f"{result.status}: {len(result.steps)} steps, {result.path_length:.1f} m", fontsize=10)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def _spaced(n: int, count: int) -> list[int]:
    """At most ``count`` evenly spaced indices of n, the first and the last included."""
    return sorted(set(np.linspace(0, n - 1, min(n, count)).round().astype(int).tolist())) if n else []


def draw_world(ax, world) -> None:
    """The bounds and the obstacles of a world on a matplotlib axis (metres), as two collections (one artist
    each however many obstacles: a building floor's 10^4 draw as fast as a room's ten)."""
    from matplotlib.collections import EllipseCollection, PolyCollection

    from .world.model import Circle

    x0, y0, x1, y1 = world.bounds
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "k-", lw=1)
    style = {"facecolor": "#555555", "edgecolor": "k", "alpha": 0.85, "linewidth": 0.5}
    polygons = [o.vertices for o in world.obstacles if not isinstance(o, Circle)]
    if polygons:
        ax.add_collection(PolyCollection(polygons, **style))
    discs = [o for o in world.obstacles if isinstance(o, Circle)]
    if discs:
        d = np.array([2 * c.radius for c in discs])
        ax.add_collection(EllipseCollection(d, d, 0.0, units="xy", offsets=np.array([c.centre for c in discs]),
                                            offset_transform=ax.transData, **style))


def draw_cycle(ax, ellipse: dict | None, pose, fov, colour: str, *, ellipse_alpha: float, fov_alpha: float) -> None:
    """One planning cycle: the 0-level set of a recorded (world-frame) ellipse, and the FOV wedge at ``pose``
    (each when given)."""
    import math

    from matplotlib.patches import Wedge

    from .core.ellipse import Ellipse

    if ellipse is not None:
        b = Ellipse(ellipse["P"], ellipse["q"], ellipse["r"]).boundary(0.0)
        ax.plot(b[:, 0], b[:, 1], "-", color=colour, lw=0.6, alpha=ellipse_alpha)
    if fov is not None:
        px, py, th = pose
        ax.add_patch(Wedge((px, py), fov.radius, math.degrees(th - fov.half_angle),
                           math.degrees(th + fov.half_angle), color="#f1c232", alpha=fov_alpha))
