"""ROS maps (map_server YAML + image) and Gazebo worlds in sound mode with a TurtleBot3, on start-goal pairs drawn
from free space.

    python3 examples/ros_maps.py MAP.yaml [WORLD.world ...] --pairs 6 --seed 7 [--min-width M]
        [--model-path DIR] [--allow-missing]

A Gazebo world is cut at the TurtleBot3's lidar height (``--slice-height``, default 0.132 m: turtlebot3_waffle.urdf
puts base_scan 0.122 m above base_link, itself 0.010 m above the floor); ``--model-path`` and ``--allow-missing``
are ``rawsafe run``'s.
For each map: ``--pairs`` start-goal pairs drawn with ``--seed`` among the points of a 0.1 m lattice at least
``--clearance`` (m) from every blocked cell (occupied or unknown), ``--distance`` (m) apart, start and goal in the
same connected region of the points that keep the robot's circumscribed disc free (so a path exists for a
round robot that size); the start heading points at the goal.  Each pair is a ``rawsafe run --world MAP``
sound-mode episode with a TurtleBot3 Waffle (footprint, diff-drive, its LDS-01's LaserScan geometry and offset),
then ``rawsafe verify --require sound`` on its log.  ``--min-width`` is the sensor assumption's width: a map
whose walls are one cell thick meets it at its resolution (the warehouse's 0.03 m, the AWS warehouse's 0.02 m).
Prints one line per episode and the totals: reached, collisions (ground truth), logs certified.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from concurrent.futures import as_completed
from pathlib import Path

from rawsafe.experiments.map_bench import TURTLEBOT3_FOOTPRINT, TURTLEBOT3_LIDAR

#: the TurtleBot3 Waffle (rawsafe.experiments.map_bench's) as rawsafe run's flags
TURTLEBOT3 = ["--footprint", str(TURTLEBOT3_FOOTPRINT), "--kinematics", "diff-drive", "--lidar",
              *(str(TURTLEBOT3_LIDAR[k]) for k in ("angle_min", "angle_increment", "count", "range_min", "range_max")),
              "--lidar-offset", *map(str, TURTLEBOT3_LIDAR["offset"])]


def run(map_yaml: str, start, goal, out: str, min_width: float | None, world_args: tuple[str, ...] = ()) -> dict:
    import contextlib
    import io

    from rawsafe.cli import main

    heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
    args = ["run", "--world", map_yaml, *TURTLEBOT3, "--start", f"{start[0]:.2f}", f"{start[1]:.2f}", f"{heading:.1f}",
            "--goal", f"{goal[0]:.2f}", f"{goal[1]:.2f}", *(["--min-width", str(min_width)] if min_width else []),
            *world_args]
    with contextlib.redirect_stdout(io.StringIO()) as printed, contextlib.redirect_stderr(io.StringIO()) as errors:
        code = main([*args, "--quiet", "--out", out])
        verified = main(["verify", str(Path(out) / "steps.jsonl"), "--require", "sound"]) if code != 2 else 2
    lines = printed.getvalue().splitlines()
    status = next((ln.split()[1] for ln in lines if ln.strip().startswith("status")), "error")
    steps = next((ln.split()[1] for ln in lines if ln.strip().startswith("steps")), "?")
    return {"map": Path(map_yaml).stem, "status": status, "steps": steps, "certified": verified == 0,
            "command": "rawsafe " + " ".join(f"'{a}'" if " " in a else a for a in args),
            "error": errors.getvalue().strip().splitlines()[-1:] if code == 2 else []}


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from rawsafe.experiments.map_bench import draw_pairs
    from rawsafe.io import Heights, load_world_file
    from rawsafe.parallel import process_pool

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("maps", nargs="+", help="map_server YAML files, Gazebo worlds (.world, .sdf)")
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--clearance", type=float, default=0.6,
                    help="start and goal this far from blocked cells (m; rawsafe run assumes the body's circumradius "
                         "+ 0.3 m free at the start)")
    ap.add_argument("--distance", type=float, nargs=2, default=(3.0, 12.0), metavar=("MIN", "MAX"),
                    help="start-goal distance (m)")
    ap.add_argument("--min-width", type=float, default=None, help="the sensor assumption's width (m; rawsafe run's)")
    ap.add_argument("--model-path", action="append", default=[], metavar="DIR")
    ap.add_argument("--slice-height", type=float, default=0.132)
    ap.add_argument("--allow-missing", action="store_true")
    ap.add_argument("--bounds", type=float, nargs=4, default=None, metavar=("X0", "Y0", "X1", "Y1"),
                    help="a Gazebo world's walls (m; default its obstacles grown by 5 m, where pairs may fall outside "
                         "a building)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="rawsafe-maps")
    args = ap.parse_args(argv)
    tasks = []
    for m in args.maps:
        gazebo = Path(m).suffix.lower() in (".world", ".sdf")
        world, _ = load_world_file(m, min_width=args.min_width or 0.05, model_path=args.model_path or None,
                                   heights=Heights(args.slice_height) if gazebo else None,
                                   bounds=args.bounds if gazebo else None)
        world_args = tuple([*(a for d in args.model_path for a in ("--model-path", d)), "--slice-height",
                            str(args.slice_height), *(["--allow-missing"] if args.allow_missing else []),
                            *(["--bounds", *map(str, args.bounds)] if args.bounds else [])]) if gazebo else ()
        pairs = draw_pairs(world, args.pairs, args.seed, args.clearance, tuple(args.distance))
        if len(pairs) < args.pairs:
            print(f"{m}: only {len(pairs)} pairs meet --clearance and --distance", file=sys.stderr)
        tasks += [(m, s, g, str(Path(args.out) / f"{Path(m).stem}_{k}"), world_args) for k, (s, g) in enumerate(pairs)]
    tally, t0 = Counter(), time.time()
    with process_pool(args.workers) as pool, tqdm(total=len(tasks), unit="episode") as bar:
        futures = [pool.submit(run, m, s, g, out, args.min_width, w) for m, s, g, out, w in tasks]
        for fut in as_completed(futures):
            r = fut.result()
            tally[r["status"]] += 1
            tally["logs certified"] += r["certified"]
            bar.write(f"{r['map']:>12}  {r['status']:<12} {r['steps']:>4} steps  "
                      f"{'certified' if r['certified'] else 'NOT certified'}  {' '.join(r['error'])}")
            if r["status"] != "reached":
                bar.write(f"              {r['command']}")
            bar.update()
    counts = ", ".join(f"{k} {v}" for k, v in sorted(tally.items()))
    print(f"{len(tasks)} episodes on {len(args.maps)} map(s) (TurtleBot3, diff-drive): {counts}; "
          f"{time.time() - t0:.0f} s")
    return 0 if tally["collided"] == 0 and tally["logs certified"] == len(tasks) else 1


if __name__ == "__main__":
    from rawsafe.cli import guarded

    sys.exit(guarded(Path(__file__).name, main))
