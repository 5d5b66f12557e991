"""The command shield around someone else's controller in an independent simulator: IR-SIM (from PyPI, the
``irsim`` extra), its differential-drive robot, its 360 deg lidar and its own "dash" controller.

    python3 examples/shield_in_irsim.py --worlds 24 --out rawsafe-irsim

Each world: a 12 x 12 m arena with random round and box obstacles between the start and the goal.  Every
0.1 s IR-SIM's dash behaviour proposes (v, w) straight at the goal (it knows nothing of the obstacles), the
lidar scan goes into :class:`rawsafe.Shield` (plant "line-then-turn": IR-SIM's integration step), the shield's
answer is what IR-SIM executes, and IR-SIM's own collision check judges it.  Unshielded, the same controller
drives into the obstacles.  Prints per world the outcome with and without the shield, and whether the
shield's episode log verifies (``rawsafe verify --require sound``); exit 1 on any shielded collision or a log
that does not verify.

With errors (``--pose-noise E_P E_DEG``: the pose the shield is given is IR-SIM's true one plus a uniform
error within that, as a localiser's; ``--range-std S``: IR-SIM's own lidar noise) the shield is told the
bounds (``--bounds E_P E_DEG RANGE_M``; by default the pose noise and 6 S) and certifies for every robot within
them: it takes each re-localised pose, and IR-SIM's collision check judges the true one.  Noise beyond the
bounds shows as re-localisation jumps larger than they allow: the shield stops for good, saying so.

With odometry (``--odometry-drift A B C_DEG D_DEG_PER_M``), as a ROS robot has ``/odom`` and ``/amcl_pose``: the
shield is given an odometry pose that drifts within that model (a random walk, rawsafe's simulated odometry;
``--drift-noise`` makes it drift by other sizes) and certifies on it alone, while the pose-noise localiser's pose
goes with each call as ``map_pose`` (recorded only).

With people (``--moving N``: N of IR-SIM's own moving obstacles, discs wandering the arena at up to
``--walker-speed`` m/s on each axis, which do not avoid the robot) and ``--obstacle-speed V`` the shield certifies
passive safety: every command leaves the robot at rest (braking at ``--max-decel``) before anything moving at V
can reach it.  The shield then models IR-SIM's step as an arc within a stated 1 cm tracking error (IR-SIM's
Euler step ends within v w dt^2 / 2 <= 7.5 mm of it) and certifies on odometry (``--odometry-drift``, by default
0.01 0.02 0.5 1 with an odometry that does not drift).  A contact is told by when it happened: while the
shielded robot moved (what passive safety rules out: exit 1), or when something ran into it standing still.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from rawsafe import Footprint, Lidar, OdometryDrift, Pose, Shield
from rawsafe.core.bounds import EXACT, ErrorBounds
from rawsafe.core.episode import verify_episode
from rawsafe.io.scenario import odometry_drift
from rawsafe.planning.simulated_error import ErrorModel, SimulatedError

LENGTH, WIDTH = 0.4, 0.3          # the robot's rectangle (m), its reference point at the centre
STEPS = 300
BEHAVIOUR = ["dash"]              # IR-SIM's controller: "dash" (straight at the goal) or "rvo" (velocity obstacles)
RANGE_STD = [0.0]                 # IR-SIM's lidar noise (m)
MOVING = [0, 0.8]                 # IR-SIM's moving obstacles: how many, and their speed limit per axis (m/s)


def world_yaml(rng: np.random.Generator) -> str:
    """An IR-SIM world: the robot at (1, 1) heading for (10, 10), obstacles scattered about the diagonal, and
    MOVING[0] discs wandering the arena."""
    obstacles = []
    for _ in range(int(rng.integers(3, 7))):
        t = float(rng.uniform(0.25, 0.85))
        x, y = 1 + 9 * t + float(rng.normal(0, 0.8)), 1 + 9 * t + float(rng.normal(0, 0.8))
        if rng.random() < 0.5:
            obstacles.append(f"  - shape: {{name: 'circle', radius: {rng.uniform(0.3, 0.9):.3f}}}\n"
                             f"    state: [{x:.3f}, {y:.3f}, 0]")
        else:
            obstacles.append(f"  - shape: {{name: 'rectangle', length: {rng.uniform(0.5, 2.0):.3f}, "
                             f"width: {rng.uniform(0.3, 0.8):.3f}}}\n"
                             f"    state: [{x:.3f}, {y:.3f}, {rng.uniform(-1.5, 1.5):.3f}]")
    return f"""world:
  height: 12
  width: 12
  step_time: 0.1
  sample_time: 0.1
  collision_mode: 'stop'
robot:
  - kinematics: {{name: 'diff'}}
    shape: {{name: 'rectangle', length: {LENGTH}, width: {WIDTH}}}
    state: [1, 1, 0.3]
    goal: [10, 10, 0]
    vel_max: [1, 1.5]
    vel_min: [-1, -1.5]
    acce: [.inf, .inf]
    behavior: {{name: '{BEHAVIOUR[0]}'}}
    sensors:
      - type: 'lidar2d'
        range_min: 0
        range_max: 4
        angle_range: {2 * math.pi!r}
        number: 721
        noise: {RANGE_STD[0] > 0}
        std: {RANGE_STD[0]}
obstacle:
""" + "\n".join(obstacles) + "\n" + _walkers_yaml(rng)


def _walkers_yaml(rng: np.random.Generator) -> str:
    n, speed = MOVING
    if not n:
        return ""
    states = [[float(rng.uniform(3, 11)), float(rng.uniform(3, 11)), 0.0] for _ in range(n)]
    goals = [[float(rng.uniform(1, 11)), float(rng.uniform(1, 11)), 0.0] for _ in range(n)]
    return f"""  - number: {n}
    distribution: {{name: 'manual'}}
    state: {states}
    goal: {goals}
    kinematics: {{name: 'omni'}}
    shape: {{name: 'circle', radius: 0.25}}
    behavior: {{name: 'dash', wander: True, range_low: [1, 1, -3.14], range_high: [11, 11, 3.14]}}
    vel_max: [{speed}, {speed}]
    vel_min: [{-speed}, {-speed}]
"""


def episode(path: Path, shielded: bool, log: list[bytes] | None, pose_noise: tuple[float, float] = (0.0, 0.0),
            bounds: ErrorBounds = EXACT, seed: int = 0, drift: OdometryDrift | None = None) -> dict:
    """One IR-SIM episode of the controller, shielded or not; the shield sees poses off by up to ``pose_noise``
    (m, rad) and is told ``bounds``; with ``drift`` it sees an odometry pose drifting by that much (and the noisy
    pose as its map pose)."""
    import irsim

    env = irsim.make(str(path), display=False, log_level="ERROR")
    robot = env.robot
    scan = robot.get_lidar_scan()
    lidar = Lidar(angle_min=float(scan["angle_min"]), angle_increment=float(scan["angle_increment"]),
                  count=len(scan["ranges"]), range_min=float(scan["range_min"]), range_max=float(scan["range_max"]))
    x, y, th = (float(v) for v in robot.state.ravel()[:3])
    plant = "arc" if bounds.moving else "line-then-turn"     # braking is certified on arcs (module docstring)
    shield = Shield(Footprint.rectangle(LENGTH, WIDTH, LENGTH / 2), lidar, Pose(x, y, th), plant=plant,
                    no_return="free", start_region_radius=0.4 if bounds.exact else None, goal=[10.0, 10.0],
                    limits=(-1.0, 1.0, -1.5, 1.5), log=log.append if log is not None else None,
                    policy="IR-SIM dash", bounds=bounds) \
        if shielded else None
    out = {"collided": False, "reached": False, "stops": 0, "slowed": 0, "lost": "", "at_rest": False}
    rng, stuck = np.random.default_rng(seed), 0
    odometry = None if drift is None else ErrorModel(SimulatedError(
        drift_m=drift.position_m, drift_per_m=drift.position_per_m, drift_rad=drift.heading_rad,
        drift_rad_per_m=drift.heading_rad_per_m, seed=seed), None)
    travelled, odom = 0.0, None
    for k in range(STEPS):
        true = Pose(*(float(v) for v in robot.state.ravel()[:3]))
        angle, r = rng.uniform(0, 2 * math.pi), pose_noise[0] * math.sqrt(rng.random())
        localised = true if k == 0 else Pose(true.x + r * math.cos(angle), true.y + r * math.sin(angle),
                                             true.theta + rng.uniform(-1, 1) * pose_noise[1])
        if odometry is not None:            # the odometry drifts with the travel the shield let through
            odom = true if k == 0 else odometry.odometry(true, travelled)
        pose = odom if odom is not None else localised
        proposal = robot.obj_behavior.gen_vel(robot.ego_object, robot.external_objects).ravel()
        v, w = float(proposal[0]), float(proposal[1])
        if shield is not None:
            shield.add_scan(np.asarray(robot.get_lidar_scan()["ranges"], float), pose)
            before = shield.odometer
            d = shield.filter(v, w, env.step_time, pose, map_pose=localised if odom is not None else None)
            v, w, travelled = d.v, d.w, shield.odometer - before
            out["stops"] += d.action == "stop"
            stuck = stuck + 1 if d.action == "stop" else 0
            out["slowed"] += d.action in ("slow", "turn")
            if d.action == "stop" and (shield.lost or shield.changed):
                out["lost"] = shield.lost or shield.changed
                break
        env.step(np.array([[v], [w]]))
        if robot.collision:
            out["collided"] = True
            out["at_rest"] = max(abs(v), abs(w)) == 0.0       # something ran into a robot standing still
            break
        if robot.arrive:
            out["reached"] = True
            break
        if stuck > 30:                      # stuck: 3 s of stops (the dash controller keeps pushing)
            break
    if shield is not None:              # a contact at rest is not one the certificate rules out
        moved_into = out["collided"] and not out["at_rest"]
        shield.close("collided" if moved_into else "reached" if out["reached"] else "stopped-safe",
                     "something ran into the robot at rest" if out["collided"] and not moved_into else
                     "IR-SIM episode ended")
    env.end(0)
    return out


def _outcome(r: dict) -> str:
    if r["collided"]:
        return "hit at rest" if r["at_rest"] else "COLLIDED"
    return "reached" if r["reached"] else "stopped"


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--controller", choices=["dash", "rvo"], default="dash", help="IR-SIM's behaviour")
    ap.add_argument("--out", default=None, help="folder for the shielded logs (default: a temporary one)")
    ap.add_argument("--pose-noise", type=float, nargs=2, default=(0.0, 0.0), metavar=("E_P", "E_DEG"),
                    help="the shield's pose off IR-SIM's by a uniform error within E_P m and E_DEG deg")
    ap.add_argument("--range-std", type=float, default=0.0, help="IR-SIM's lidar noise, its std (m)")
    ap.add_argument("--bounds", type=float, nargs=3, default=None, metavar=("E_P", "E_DEG", "RANGE_M"),
                    help="the bounds the shield is told (default: the pose noise and 6 range-std)")
    ap.add_argument("--odometry-drift", type=float, nargs=4, default=None, metavar=("A", "B", "C_DEG", "D_DEG_M"),
                    help="the shield certifies on odometry drifting at most A + B s m, C + D s deg (s: travel)")
    ap.add_argument("--drift-noise", type=float, nargs=4, default=None, metavar=("A", "B", "C_DEG", "D_DEG_M"),
                    help="the simulated odometry drifts by these sizes (default: the --odometry-drift model)")
    ap.add_argument("--moving", type=int, default=0, metavar="N", help="N of IR-SIM's moving obstacles (default 0)")
    ap.add_argument("--walker-speed", type=float, default=0.8, help="their speed limit per axis (m/s, default 0.8)")
    ap.add_argument("--obstacle-speed", type=float, default=None, metavar="V",
                    help="certify passive safety against anything moving at <= V m/s")
    ap.add_argument("--max-decel", type=float, default=1.0, help="braking stated with --obstacle-speed (m/s^2)")
    args = ap.parse_args(argv)
    MOVING[:] = [args.moving, args.walker_speed]
    if args.obstacle_speed is not None and args.odometry_drift is None:
        args.odometry_drift, args.drift_noise = [0.01, 0.02, 0.5, 1.0], args.drift_noise or [0.0, 0.0, 0.0, 0.0]
    rng = np.random.default_rng(args.seed)
    BEHAVIOUR[0] = args.controller
    RANGE_STD[0] = args.range_std
    noise = (args.pose_noise[0], math.radians(args.pose_noise[1]))
    b = args.bounds or (args.pose_noise[0], args.pose_noise[1], 6 * args.range_std)
    model = None if args.odometry_drift is None else odometry_drift(args.odometry_drift, "--odometry-drift")
    noise_drift = odometry_drift(args.drift_noise, "--drift-noise") if args.drift_noise is not None else model
    moving = {} if args.obstacle_speed is None else {"obstacle_speed": args.obstacle_speed, "decel": args.max_decel,
                                                     "tracking_m": 0.01}
    bounds = ErrorBounds(pose_m=b[0], pose_rad=math.radians(b[1]), range_m=b[2], odometry=model, **moving)
    out = Path(args.out or tempfile.mkdtemp(prefix="rawsafe-irsim-"))
    out.mkdir(parents=True, exist_ok=True)
    totals = {"unshielded collisions": 0, "shielded collisions": 0, "shielded hit at rest": 0, "shielded reached": 0,
              "logs certified": 0}
    for k in tqdm(range(args.worlds), unit="world"):
        world = out / f"world_{k}.yaml"
        world.write_text(world_yaml(rng))
        plain = episode(world, False, None)
        lines: list[bytes] = []
        shielded = episode(world, True, lines, noise, bounds, seed=args.seed * 1000 + k, drift=noise_drift)
        (out / f"world_{k}.jsonl").write_bytes(b"".join(line + b"\n" for line in lines))
        checked = verify_episode(lines)
        verdict = checked.verdict
        totals["unshielded collisions"] += plain["collided"]
        totals["shielded collisions"] += shielded["collided"] and not shielded["at_rest"]
        totals["shielded hit at rest"] += shielded["collided"] and shielded["at_rest"]
        totals["shielded reached"] += shielded["reached"]
        totals["logs certified"] += verdict == "certified"
        tqdm.write(f"world {k:2d}: unshielded {_outcome(plain)}; shielded {_outcome(shielded)} ({shielded['slowed']} "
                   f"slowed, {shielded['stops']} stops), log {verdict}"
                   + (f"; {shielded['lost'][:90]}" if shielded["lost"] else "")
                   + (f"; verify: {checked.problems[0][:120]}" if checked.problems else ""))
    print(f"{args.worlds} IR-SIM worlds ({args.controller}; {bounds.describe()}): "
          + ", ".join(f"{k} {v}" for k, v in totals.items()) + f"; logs in {out}")
    return 0 if totals["shielded collisions"] == 0 and totals["logs certified"] == args.worlds else 1


if __name__ == "__main__":
    from rawsafe.cli import guarded

    sys.exit(guarded(Path(__file__).name, main))
