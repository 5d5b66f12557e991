"""The BARN benchmark's worlds at real scale, as a user would run them (``rawsafe run --world``).

    python3 examples/barn_worlds.py PATH/TO/jackal_helper/worlds/BARN --every 10 [--kinematics diff-drive]

For every ``--every``-th ``world_N.world`` of the BARN dataset (Perille et al., 2020; the worlds of
github.com/Daffan/the-barn-challenge, MIT licence): a sound-mode episode with the Clearpath Jackal's footprint
from its start (-2.25, 3) facing +y to its goal (-2.25, 13), then ``rawsafe verify --require sound`` on the
log (``--robot-radius R``: a round robot instead).  ``--typical-bounds`` states a real robot's errors in the map
frame (5 cm / 1 deg of pose, 3 cm of range, 2 cm of tracking, braking at 1 m/s^2); ``--drift-bounds`` states the
same with the pose term as odometry drift (1 cm + 2 % of travel, 0.5 deg + 1 deg/m), the localiser's 5 cm / 1 deg
placing only the goal; ``--worst-errors`` makes the simulated robot err at those sizes, worst-case-seeking.
By default the robot sees with the paper's sensor (a ±60 deg field of view, 5 m); ``--ust10`` gives it the lidar
BARN's ``run.py`` mounts on the Jackal instead, a Hokuyo UST-10LX (270 deg in 0.25 deg steps, 1081 rays, 0.06-10 m
as its datasheet states, 6.5 cm behind the centre).
Prints one line per world and the totals: reached, collisions (ground truth), logs certified.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from concurrent.futures import as_completed
from pathlib import Path

JACKAL = "[[0.254, 0.215], [0.254, -0.215], [-0.254, -0.215], [-0.254, 0.215]]"


#: the typical bounds: 5 cm / 1 deg of pose, 3 cm of range, 2 cm of tracking, braking at 1 m/s^2
TYPICAL_BOUNDS = ["--pose-error", "0.05", "1", "--range-error", "0.03", "--tracking-error", "0.02", "--max-decel", "1"]
#: the same with the pose term as odometry drift: 1 cm + 2 % of travel, 0.5 deg + 1 deg/m
DRIFT_BOUNDS = ["--odometry-drift", "0.01", "0.02", "0.5", "1", *TYPICAL_BOUNDS]
#: a Hokuyo UST-10LX as BARN's run.py mounts it on the Jackal (JACKAL_LASER_MODEL=ust10, offset -0.065 0 0.01)
UST10 = ["--lidar", "-2.356194490192345", "0.004363323129985824", "1081", "0.06", "10", "--lidar-offset", "-0.065",
         "0", "0"]
#: worst-case-seeking simulated errors of those sizes
WORST_ERRORS = "drift=0.01,0.02,0.5,1 pose=0.05,1 range=0.03 tracking=0.02 seed={seed} worst"


def run(world: str, out: str, kinematics: str, robot_radius: float | None = None, bounds: str = "",
        worst: bool = False, ust10: bool = False) -> dict:
    import contextlib
    import io

    from rawsafe.cli import main

    body = ["--footprint", JACKAL] if robot_radius is None else ["--robot-radius", str(robot_radius)]
    args = ["run", "--world", world, *body, "--start", "-2.25", "3", "90", "--goal", "-2.25", "13",
            "--kinematics", kinematics, "--quiet", "--out", out,
            *{"typical": TYPICAL_BOUNDS, "drift": DRIFT_BOUNDS}.get(bounds, []), *(UST10 if ust10 else [])]
    if worst:
        args += ["--simulate-error", WORST_ERRORS.format(seed=int(Path(world).stem.split("_")[1]))]
    with contextlib.redirect_stdout(io.StringIO()) as printed, contextlib.redirect_stderr(io.StringIO()):
        code = main(args)
        verified = main(["verify", str(Path(out) / "steps.jsonl"), "--require", "sound"]) if code != 2 else 2
    status = next((ln.split()[1] for ln in printed.getvalue().splitlines() if ln.strip().startswith("status")), "error")
    reason = next((ln.split("(", 1)[-1].rstrip(")") for ln in printed.getvalue().splitlines()
                   if ln.strip().startswith("status")), "")
    return {"world": Path(world).stem, "status": status, "certified": verified == 0, "reason": reason}


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from rawsafe.parallel import process_pool

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--offset", type=int, default=0, help="worlds N with N %% every == offset (default 0)")
    ap.add_argument("--kinematics", choices=["car", "diff-drive"], default="car")
    ap.add_argument("--robot-radius", type=float, help="a round robot of this radius (m) instead of the Jackal")
    ap.add_argument("--typical-bounds", action="store_true",
                    help="state 5 cm / 1 deg of pose error, 3 cm of range, 2 cm of tracking, braking at 1 m/s^2")
    ap.add_argument("--drift-bounds", action="store_true",
                    help="the same errors with the pose term as odometry drift (1 cm + 2 %% of travel, 0.5 deg + "
                         "1 deg/m)")
    ap.add_argument("--worst-errors", action="store_true",
                    help="the simulated robot errs at the stated sizes, worst-case-seeking")
    ap.add_argument("--ust10", action="store_true",
                    help="the Jackal's UST-10LX lidar (270 deg, 0.25 deg, 10 m) instead of the paper's 120 deg sensor")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="rawsafe-barn")
    args = ap.parse_args(argv)
    worlds = sorted(Path(args.folder).glob("world_*.world"), key=lambda p: int(p.stem.split("_")[1]))
    worlds = [w for w in worlds if int(w.stem.split("_")[1]) % args.every == args.offset]
    tally, t0 = Counter(), time.time()
    with process_pool(args.workers) as pool, tqdm(total=len(worlds), unit="world") as bar:
        bounds = "drift" if args.drift_bounds else "typical" if args.typical_bounds else ""
        futures = [pool.submit(run, str(w), str(Path(args.out) / w.stem), args.kinematics, args.robot_radius,
                               bounds, args.worst_errors, args.ust10)
                   for w in worlds]
        for fut in as_completed(futures):
            r = fut.result()
            tally[r["status"]] += 1
            tally["logs certified"] += r["certified"]
            bar.write(f"{r['world']:>10}  {r['status']:<12} {'certified' if r['certified'] else 'NOT certified'}"
                      + (f"  ({r['reason']})" if r["status"] != "reached" else ""))
            bar.update()
    robot = ("Jackal" if args.robot_radius is None else f"disc {args.robot_radius:g} m") + \
        {"drift": ", drift bounds", "typical": ", typical bounds"}.get(bounds, "") + \
        (", worst-case errors" if args.worst_errors else "") + (", UST-10LX lidar" if args.ust10 else "")
    counts = ", ".join(f"{k} {v}" for k, v in sorted(tally.items()))
    print(f"{len(worlds)} BARN worlds ({robot}, {args.kinematics}): {counts}; {time.time() - t0:.0f} s")
    return 0 if tally["collided"] == 0 and tally["logs certified"] == len(worlds) else 1


if __name__ == "__main__":
    from rawsafe.cli import guarded

    sys.exit(guarded(Path(__file__).name, main))
