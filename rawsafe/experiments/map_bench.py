"""``rawsafe bench`` on maps: what a step costs on a building floor against a room-sized map, side by side.

A step here is everything the simulation does per planning cycle -- the simulated scan (ray casting), the
sound planner's cycle, the ground-truth check of the driven motion -- timed as the wall-clock interval between
successive cycles of a TurtleBot3 episode (Waffle footprint, diff-drive, its LDS-01's rays; the set-up before the
first cycle -- reading nothing, building the known-free map -- is not a step).  By default both
maps are generated the same way (:func:`floor_plan`: rooms off corridors, doors, furniture), a 384 x 384-cell
one (the size of the TurtleBot3 sandbox map) and a 1165 x 945-cell one (Willow Garage's floor) at 0.05 m, and
read through the ROS map loader as a user's map would be; ``rawsafe bench --maps SMALL LARGE`` times two real
maps (ROS map YAML or Gazebo world) instead.  Memory: the peak of Python's allocations (tracemalloc, numpy's
included) while the map is read and one episode runs.
"""

from __future__ import annotations

import math
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from scipy import ndimage

#: TurtleBot3 Waffle: footprint (turtlebot3_navigation2's waffle.yaml), LDS-01 scan (360 rays, 0.12-3.5 m) and
#: its offset from base_link (turtlebot3_waffle.urdf: base_scan at x = -0.064 m)
TURTLEBOT3_FOOTPRINT = [[-0.205, -0.155], [-0.205, 0.155], [0.077, 0.155], [0.077, -0.155]]
TURTLEBOT3_CIRCUMRADIUS = math.hypot(0.205, 0.155)
TURTLEBOT3_LIDAR = {"angle_min": 0.0, "angle_increment": 0.017493396, "count": 360, "range_min": 0.12,
                    "range_max": 3.5, "offset": [-0.064, 0.0, 0.0]}
#: the generated maps: the TurtleBot3 sandbox map's size and Willow Garage's, in cells of RESOLUTION_M
SMALL_CELLS, LARGE_CELLS, RESOLUTION_M = (384, 384), (1165, 945), 0.05
#: start and goal this far (m) from every obstacle, the first of these that a map has pairs for; the start disc
#: assumed free is 5 cm less
CLEARANCES_M = (0.6, 0.45)
#: the lattice start and goal points are drawn on (m)
LATTICE_M = 0.1


def floor_plan(cols: int, rows: int, seed: int) -> np.ndarray:
    """A building floor as a map image (uint8, 0 occupied, 254 free): outer walls, a corridor every ~8 m each
    way, rooms between them walled 0.15 m thick with a 1 m door each, a few pieces of furniture per room, and
    faces ragged by a cell here and there as a SLAM map's are (what makes a real floor ~10^4 rectangles)."""
    rng = np.random.default_rng(seed)
    img = np.full((rows, cols), 254, np.uint8)
    t, door = 3, 20                                            # wall thickness and door width, in cells
    img[:t], img[-t:], img[:, :t], img[:, -t:] = 0, 0, 0, 0
    xs = list(range(0, cols, 160)) + [cols]
    ys = list(range(0, rows, 160)) + [rows]
    for x0, x1 in zip(xs, xs[1:], strict=False):
        for y0, y1 in zip(ys, ys[1:], strict=False):
            # a block of rooms inside a 1.5 m corridor ring
            bx0, bx1, by0, by1 = x0 + 30, x1 - 30, y0 + 30, y1 - 30
            if bx1 - bx0 < 60 or by1 - by0 < 60:
                continue
            mid = (by0 + by1) // 2
            for yy in (by0, mid, by1 - t):
                img[yy:yy + t, bx0:bx1] = 0
            for xx in range(bx0, bx1, 50):
                img[by0:by1, xx:xx + t] = 0
            img[by0:by1, bx1 - t:bx1] = 0
            for xx in range(bx0, bx1 - 50, 50):                   # a door from each room to the corridor
                img[by0:by0 + t, xx + 15:xx + 15 + door] = 254
                img[by1 - t:by1, xx + 15:xx + 15 + door] = 254
            for _ in range(3 * max(1, (bx1 - bx0) // 50)):        # furniture: tables, shelves
                w, h = rng.integers(6, 24, 2)
                fx = rng.integers(bx0 + 8, max(bx0 + 9, bx1 - w - 8))
                fy = rng.integers(by0 + 8, max(by0 + 9, by1 - h - 8))
                img[fy:fy + h, fx:fx + w] = 0
    solid = img == 0
    face = ndimage.binary_dilation(solid) & ~solid
    img[face & (rng.random(img.shape) < 0.3)] = 0
    return img


def _write_map(img: np.ndarray, folder: Path, name: str) -> Path:
    rows, cols = img.shape
    (folder / f"{name}.pgm").write_bytes(f"P5\n{cols} {rows}\n255\n".encode() + img.tobytes())
    yaml = folder / f"{name}.yaml"
    yaml.write_text(f"image: {name}.pgm\nresolution: {RESOLUTION_M}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yaml


def draw_pairs(world, count: int, seed: int, clearance: float, distance: tuple[float, float],
               body_radius: float = TURTLEBOT3_CIRCUMRADIUS) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (start, goal) points (m), fewer when the world has no more: drawn with ``seed`` among the points
    of a LATTICE_M lattice at least ``clearance`` from every obstacle, ``distance`` (min, max) apart, start and
    goal in one connected region of the points that keep a disc of ``body_radius`` free (so a path exists for a
    round robot that size).

    Blocked lattice cells: every cell that an obstacle's bounding box overlaps (so no wall thinner than the
    lattice slips between its points); distances from the cells' centres to the nearest blocked centre less half
    a cell's diagonal are at most the true clearance."""
    x0, y0, x1, y1 = world.bounds
    shape = (math.ceil((x1 - x0) / LATTICE_M), math.ceil((y1 - y0) / LATTICE_M))
    blocked = np.zeros(shape, dtype=bool)
    blocked[[0, -1], :] = blocked[:, [0, -1]] = True
    box = world._boxes()[0]
    i0 = np.floor((box.lo - (x0, y0)) / LATTICE_M).astype(int).clip(0)
    i1 = np.floor((box.hi - (x0, y0)) / LATTICE_M).astype(int)
    for (a, b), (c, d) in zip(i0.tolist(), i1.tolist(), strict=True):
        blocked[a:c + 1, b:d + 1] = True
    clear = ndimage.distance_transform_edt(~blocked) * LATTICE_M - LATTICE_M / math.sqrt(2)
    centres = np.stack(np.meshgrid(x0 + LATTICE_M * (np.arange(shape[0]) + 0.5),
                                   y0 + LATTICE_M * (np.arange(shape[1]) + 0.5), indexing="ij"), -1)
    region, _ = ndimage.label(clear > body_radius, structure=np.ones((3, 3)))
    candidates = np.argwhere(clear >= clearance)
    rng, out = np.random.default_rng(seed), []
    for _ in range(200 * count):
        if len(out) == count or len(candidates) < 2:
            break
        a, b = (tuple(c) for c in candidates[rng.choice(len(candidates), 2, replace=False)])
        s, g = centres[a], centres[b]
        if region[a] == region[b] and distance[0] <= np.hypot(*(g - s)) <= distance[1]:
            out.append((s, g))
    return out


def _episode(world, start: np.ndarray, goal: np.ndarray, clearance: float) -> tuple[list[float], str]:
    """Per-step wall-clock times (s) of one sound-mode TurtleBot3 episode, and its status (the robot set up as
    ``rawsafe run`` sets it up from its flags; the start disc assumed free within ``clearance`` of the start)."""
    from ..io import scenario_from_dict
    from ..planning import PlannerConfig, run_episode

    heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
    sc = scenario_from_dict({"world": world, "start": [float(start[0]), float(start[1]), heading],
                             "goal": [float(goal[0]), float(goal[1])],
                             "params": {"footprint": TURTLEBOT3_FOOTPRINT, "kinematics": "diff-drive",
                                        "lidar": TURTLEBOT3_LIDAR, "initial_free_radius": clearance - 0.05}})
    marks: list[float] = []
    result = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "sound"),
                         on_step=lambda _: marks.append(time.perf_counter()))
    return list(np.diff(marks)), str(result.status)        # from one cycle to the next: the set-up is not a step


def _load(path: Path):
    from ..io import load_world_file

    return load_world_file(path)[0]


def bench_maps(small: str | Path | None = None, large: str | Path | None = None, episodes: int = 5,
               seed: int = 7) -> str:
    """The table (module docstring): per map, its cells or obstacles, the steps timed, the median and p95 step
    and the peak memory; then the large / small ratio of the medians (same run)."""
    with tempfile.TemporaryDirectory() as tmp:
        maps = []
        for name, given, cells in (("small", small, SMALL_CELLS), ("large", large, LARGE_CELLS)):
            path = Path(given) if given is not None else _write_map(floor_plan(*cells, seed), Path(tmp), name)
            label = f"{path.name}" if given is not None else f"generated floor {cells[0]} x {cells[1]} cells"
            maps.append((label, path))
        rows, medians = [], []
        for label, path in maps:
            world = _load(path)
            steps, statuses = [], []
            for clearance in CLEARANCES_M:          # a tight arena (the TurtleBot3 world's) has no 0.6 m spots
                drawn = draw_pairs(world, episodes, seed, clearance, (1.5, 8.0))
                if drawn:
                    break
            for s, g in drawn:
                times, status = _episode(world, s, g, clearance)
                steps += times
                statuses.append(status)
            tracemalloc.start()
            w = _load(path)
            if drawn:
                _episode(w, *drawn[0], clearance)
            peak = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
            x0, y0, x1, y1 = world.bounds
            medians.append(float(np.median(steps)) if steps else float("nan"))
            rows.append(f"| {label} ({x1 - x0:.0f} x {y1 - y0:.0f} m, {len(world.obstacles)} obstacles) | "
                        f"{len(statuses)} ({', '.join(sorted(set(statuses)))}) | {len(steps)} | "
                        f"{1e3 * medians[-1]:.0f} | {1e3 * np.percentile(steps, 95) if steps else float('nan'):.0f} | "
                        f"{peak:.0f} |")
    return ("| map (TurtleBot3, sound mode) | episodes | steps | median ms per step | p95 ms | peak MB |\n"
            "|---|---:|---:|---:|---:|---:|\n" + "\n".join(rows) +
            f"\nlarge / small median step (same run): {medians[1] / medians[0]:.2f}x; a step is the scan, the "
            "planner's cycle and the ground-truth check of what it drove")
