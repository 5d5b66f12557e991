"""People and other robots around a shielded robot: the static world stopped at the first contradiction, the map
rebuilt from each contradicting scan, and passive safety with a stated obstacle speed, side by side.

    python3 examples/people_and_robots.py --scenes 40 --out rawsafe-people

First the issue's scenes: a 0.4 x 0.3 m robot with a 360 deg / 1 deg lidar driving at 0.5 m/s in 0.1 s cycles
toward a goal 6 m ahead, and a person (a 0.25 m disc) who steps in 1.2 m ahead and stands, one who walks in at
1.4 m/s, one crossing at 1 m/s and one walking toward the robot at 1 m/s.  Then ``--scenes`` random rooms of
``rawsafe fuzz --property moving`` (walkers within 1.5 m/s) and, for the cost of the argument when nothing moves,
the same rooms without their walkers.  For each mode: reached, contacts while the robot moved (what passive safety
rules out), contacts at rest (something walked into a standing robot), the median time to the goal, and whether
every log verified certified.  A figure (``moving.png``) shows one scene's robot path and walkers' tracks.
``--planner``: rawsafe's own planner in the first ``--planner-rooms`` of them too (sound mode, memory policy, the
same body and a 360 deg / 1 deg lidar), static and with the stated speed, with and without the walkers.
Exit 1 if a contact while moving happens in the obstacle-speed mode, or one of its logs does not verify.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from pathlib import Path

import numpy as np

from rawsafe import ErrorBounds, Lidar, Pose
from rawsafe.testing.moving import (
    CAMPAIGN_DECEL,
    CAMPAIGN_SPEED,
    MovingOutcome,
    moving_scenes,
    scene_world,
    shield_episode,
)
from rawsafe.world import World
from rawsafe.world.walkers import Walker

LIDAR = Lidar(angle_min=-math.pi, angle_increment=math.radians(1.0), count=360, range_max=5.0)
OPEN = World((-10, -10, 10, 10))
ISSUE_SCENES = {
    "steps in, stands": [Walker([[1.4, 1.6], [1.4, 0.0]], 8.0, 0.125, "once", delay=0.2)],
    "walks in (1.4 m/s), stands": [Walker([[1.4, 1.6], [1.4, 0.0]], 1.4, 0.125, "once", delay=0.2)],
    "crosses (1 m/s)": [Walker([[1.6, 3.0], [1.6, -3.0]], 1.0, 0.125, "once")],
    "walks toward it (1 m/s)": [Walker([[4.0, 0.0], [-4.0, 0.0]], 1.0, 0.125, "once")],
}
MODES = {"static, stop": (ErrorBounds(), "stop"), "static, rebuild": (ErrorBounds(), "rebuild"),
         f"obstacle speed {CAMPAIGN_SPEED:g} m/s": (ErrorBounds(decel=CAMPAIGN_DECEL, obstacle_speed=CAMPAIGN_SPEED),
                                                    "stop")}


def _row(name: str, outs: list[MovingOutcome]) -> str:
    reached = [o for o in outs if o.status == "reached"]
    timed = [o.time for o in reached if o.time is not None]       # a static planner keeps no clock
    ttg = f"{statistics.median(timed):.1f}" if timed else "-"
    return (f"| {name} | {len(reached)}/{len(outs)} | {sum(o.moving_collision is not None for o in outs)} | "
            f"{sum(o.rest_collision is not None for o in outs)} | {ttg} | "
            f"{sum(o.verdict == 'certified' for o in outs)}/{len(outs)} |")


def _planner(world: World, walkers: list[Walker], start: Pose, goal: np.ndarray, bounds: ErrorBounds
             ) -> MovingOutcome:
    """rawsafe's planner in the room (rawsafe run with the scenario's walkers), as a MovingOutcome."""
    from rawsafe.core.episode import verify_episode
    from rawsafe.core.footprint import Footprint
    from rawsafe.planning import PlannerConfig, run_episode

    cfg = PlannerConfig(footprint=Footprint.rectangle(0.4, 0.3, 0.2), kinematics="diff-drive", lidar=LIDAR,
                        bounds=bounds, max_steps=3000 if bounds.moving else 400, goal_tolerance=0.3)
    lines: list[bytes] = []
    res = run_episode(world, start, goal, cfg, log=lines.append, walkers=walkers)
    moved_into = (0.0, res.collision_pose) if str(res.status) == "collided" else None
    return MovingOutcome(str(res.status), moved_into, res.contacts_at_rest[0] if res.contacts_at_rest else None,
                         len(res.steps), res.time, verify_episode(lines).verdict)


def _scenes(n: int, seed: int) -> list[dict]:
    from hypothesis import HealthCheck, given, settings
    from hypothesis import seed as hseed

    docs: list[dict] = []

    @hseed(seed)
    @settings(max_examples=4 * n, database=None, suppress_health_check=list(HealthCheck), deadline=None)
    @given(moving_scenes())
    def collect(doc: dict) -> None:
        if not doc["faster"] and len(docs) < n and doc not in docs:
            docs.append(doc)

    collect()
    return docs


def _figure(path: Path, world: World, walkers: list[Walker], out: MovingOutcome) -> None:
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = [json.loads(line) for line in out.lines if b'"record":"step"' in line]
    xy = np.array([s["pose"][:2] for s in steps])
    fig, ax = plt.subplots(figsize=(8, 4.5))
    x0, y0, x1, y1 = world.bounds
    ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=2, color="k"))
    for c in world.circles():
        ax.add_patch(plt.Circle(c.centre, c.radius, color="0.6"))
    times = np.arange(0.0, out.time, 0.1)
    for k, w in enumerate(walkers):
        track = np.array([w.position(t) for t in times])
        ax.plot(track[:, 0], track[:, 1], "--", lw=1, color=f"C{k + 1}", label=f"walker {k} ({w.speed:.2f} m/s)")
    ax.plot(xy[:, 0], xy[:, 1], "-", lw=2, color="C0", label="shielded robot")
    if out.rest_collision is not None:
        p = out.rest_collision[1]
        ax.plot(p.x, p.y, "x", ms=10, color="C3", label="walked into it at rest")
    ax.set_aspect("equal")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(f"obstacle speed {CAMPAIGN_SPEED:g} m/s: {out.status} in {out.time:.1f} s, log {out.verdict}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=40, help="random rooms (default 40)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="rawsafe-people", help="folder for the figure")
    ap.add_argument("--planner", action="store_true", help="rawsafe's planner in the first rooms too")
    ap.add_argument("--planner-rooms", type=int, default=10, help="how many rooms the planner runs (default 10)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("| the issue's scene | mode | outcome | contact while moving | contact at rest | log | decisions |\n"
          "|---|---|---|---|---|---|---|")
    bad = 0
    for scene, walkers in ISSUE_SCENES.items():
        for mode, (bounds, on_change) in MODES.items():
            o = shield_episode(OPEN, walkers, Pose(0.0, 0.0, 0.0), [6.0, 0.0], bounds, lidar=LIDAR, max_time=20.0,
                               on_change=on_change)
            bad += bounds.moving and (o.moving_collision is not None or o.verdict != "certified")
            print(f"| {scene} | {mode} | {o.status} ({o.time:.1f} s) | {'yes' if o.moving_collision else 'no'} | "
                  f"{'yes' if o.rest_collision else 'no'} | {o.verdict} | "
                  f"{', '.join(f'{k} {v}' for k, v in sorted(o.actions.items()))} |")
    docs = _scenes(args.scenes, args.seed)
    rows: dict[str, list[MovingOutcome]] = {}
    shown = None
    for n, doc in enumerate(tqdm(docs, unit="scene")):
        world, walkers, start, goal = scene_world(doc)
        for mode, (bounds, on_change) in MODES.items():
            o = shield_episode(world, walkers, start, goal, bounds, on_change=on_change)
            rows.setdefault(mode, []).append(o)
            if bounds.moving:
                bad += o.moving_collision is not None or o.verdict != "certified"
                if o.status == "reached" and walkers and (shown is None or len(walkers) > len(shown[1])):
                    shown = (world, walkers, o)
            if mode != "static, rebuild":           # what the argument costs when nothing moves
                rows.setdefault(f"{mode}, the room without its walkers", []).append(
                    shield_episode(world, [], start, goal, bounds, on_change=on_change))
            if args.planner and n < args.planner_rooms and mode != "static, rebuild":
                for name, people in ((f"planner, {mode}", walkers), (f"planner, {mode}, the room without its walkers",
                                                                      [])):
                    o = _planner(world, people, start, goal, bounds)
                    rows.setdefault(name, []).append(o)
                    bad += bounds.moving and (o.moving_collision is not None or o.verdict != "certified")
    print(f"\n{len(docs)} random rooms (rawsafe fuzz --property moving, walkers within {CAMPAIGN_SPEED:g} m/s):\n")
    print("| mode | reached | contacts while moving | contacts at rest | median time to goal (s) | logs certified |\n"
          "|---|---:|---:|---:|---:|---:|")
    for name, outs in rows.items():
        print(_row(name, outs))
    if shown is not None:
        _figure(out / "moving.png", *shown)
        print(f"\nfigure: {out / 'moving.png'}")
    return 1 if bad else 0


if __name__ == "__main__":
    from rawsafe.cli import guarded

    sys.exit(guarded(Path(__file__).name, main))
