"""Scenario files (JSON or TOML): a world, a start pose, a goal, and planner parameter overrides.

JSON::

    {"name": "...", "world": {"bounds": [0, 0, 30, 20],
                              "obstacles": [{"polygon": [[8, 6], [11, 6], [11, 12], [8, 12]]},
                                            {"circle": [18, 9], "radius": 1.5}]},
     "start": [2, 9, 0], "goal": [26, 10],
     "params": {"max_steps": 200, "fov_radius": 5.0, "fov_half_angle_deg": 60, "dr": 0.2, "dtheta_deg": 1}}

``start`` is (x m, y m, heading deg).  The robot: ``params.footprint`` (optional) the body's vertices
[[x, y], ...] in metres, robot frame, or a Nav2 footprint string "[[x, y], ...]", or ``params.robot_radius``
(m; default the 1 m square), ``params.kinematics`` ("car", the default, or "diff-drive") and
``params.turning_radius`` (m, a car's).  The lidar: ``params.lidar`` {angle_min, angle_increment (rad),
count, range_min, range_max (m), offset [x, y, yaw] (its pose on the body), trusted_range (m, optional)}
as a LaserScan states them (default: rays every ``sensor_resolution_deg`` across the FOV).  The sound mode's
sensor assumption: ``params.min_width`` (m; default 0.05; a grid map of resolution r meets it with r).  ``world`` is
the world itself or the path of a world file relative to the scenario file (a Gazebo .world / .sdf, a
ROS map .yaml, a rawsafe world .json).  Errors name the file, the field and the value.

A *suite file* holds one world and several start-goal pairs (``"pairs": [{"start": [x, y, deg], "goal":
[x, y]}, ...]``, written by :func:`write_suite`); ``Suite.scenario(k)`` is pair k as a scenario.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ..core.bounds import ErrorBounds
from ..core.drift import OdometryDrift
from ..core.footprint import Footprint, Pose
from ..errors import InvalidArgument
from ..filter.api import Backend
from ..filter.grid import FieldOfView
from ..modes import Mode
from ..world import World, validate_start_goal, world_from_dict, world_to_dict

_PARAMS = {"max_steps", "dt_max", "goal_tolerance", "fov_radius", "fov_half_angle_deg", "dr", "dtheta_deg",
           "sensor_resolution_deg", "mode", "backend", "initial_free_radius", "start_free_margin", "footprint",
           "robot_radius", "turning_radius", "kinematics", "lidar", "min_width", "bounds", "policy", "candidates",
           "min_step", "paper_min_step", "known_free_cell"}
_INTEGER_PARAMS = {"max_steps", "candidates"}
#: the planner's kinematics (rawsafe.planning.config.Kinematics)
KINEMATICS = ("car", "diff-drive")
#: top-level keys of a scenario file (name, description and found_by are free text)
_KEYS = {"name", "description", "found_by", "world", "start", "goal", "params", "walkers"}
#: file name endings load_scenario reads
SUFFIXES = (".json", ".toml")


def _number(value: object, field: str) -> float:
    """A finite number written as one (a string or a boolean is refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidArgument(field, f"must be a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Scenario:
    """A world, a start pose (radians), a goal (m) and the file's parameter overrides (validated, as written;
    :meth:`rawsafe.planning.PlannerConfig.from_scenario` turns them into a planner configuration)."""

    name: str
    world: World
    start: Pose
    goal: np.ndarray
    params: dict
    #: people and other robots moving through the world (rawsafe.world.walkers; need ``bounds.obstacle_speed``)
    walkers: tuple = ()
    #: what the world file held besides its obstacles (rawsafe.io.WorldImport), for a world read from a file
    imported: object = field(default=None, compare=False)

    def to_dict(self) -> dict:
        return {"name": self.name, "world": world_to_dict(self.world),
                "start": [self.start.x, self.start.y, math.degrees(self.start.theta)],
                "goal": self.goal.tolist(), "params": self.params,
                **({"walkers": [walker_to_dict(w) for w in self.walkers]} if self.walkers else {})}


def scenario_from_dict(doc: object, base: Path | None = None) -> Scenario:
    """Build and validate a scenario (start collision-free, goal in free space) from a parsed document; a world
    given as a file name is read relative to ``base`` (the scenario file's folder), its import report kept in
    ``imported``; a :class:`~rawsafe.world.World` is taken as it is."""
    if not isinstance(doc, dict):
        raise InvalidArgument("scenario", f"must be an object, got {type(doc).__name__}")
    unknown = sorted(set(doc) - _KEYS)
    if unknown:
        raise InvalidArgument(unknown[0], f"is not a scenario key; known: {sorted(_KEYS)}")
    for key in ("world", "start", "goal"):
        if key not in doc:
            raise InvalidArgument(key, "is missing")
    if isinstance(doc["world"], str):
        from .world_files import load_world_file

        world, imported = load_world_file((base or Path.cwd()) / doc["world"])
    elif isinstance(doc["world"], World):
        world = doc["world"]
    else:
        world = world_from_dict(doc["world"])
    start = doc["start"]
    if not (isinstance(start, list) and len(start) == 3):
        raise InvalidArgument("start", f"must be [x, y, heading_deg], got {start!r}")
    x, y, heading = (_number(v, f"start[{i}]") for i, v in enumerate(start))
    pose = Pose(x, y, math.radians(heading))
    goal = doc["goal"]
    if not (isinstance(goal, list) and len(goal) == 2):
        raise InvalidArgument("goal", f"must be [x, y], got {goal!r}")
    goal = [_number(v, f"goal[{i}]") for i, v in enumerate(goal)]
    params = doc.get("params", {})
    if not isinstance(params, dict) or set(params) - _PARAMS:
        bad = sorted(set(params) - _PARAMS) if isinstance(params, dict) else params
        raise InvalidArgument("params", f"unknown parameter(s) {bad!r}; known: {sorted(_PARAMS)}")
    _check_params(params)
    walkers = doc.get("walkers", [])
    if not isinstance(walkers, list):
        raise InvalidArgument("walkers", f"must be a list of walkers, got {walkers!r}")
    sc = Scenario(str(doc.get("name", "scenario")), world, pose, np.array(goal, dtype=float), dict(params),
                  tuple(walker_from_dict(w, f"walkers[{i}]") for i, w in enumerate(walkers)),
                  imported if isinstance(doc["world"], str) else None)
    validate_start_goal(world, pose, sc.goal, scenario_footprint(sc.params))
    return sc


def walker_from_dict(d: object, field: str):
    """{path [[x, y], ...] (m), speed (m/s), radius (m, default 0.25), mode ("once" | "pace" | "loop"), delay (s),
    yields (bool)}: a person or robot walking a path (rawsafe.world.walkers.Walker)."""
    from ..world.walkers import Walker

    keys = {"path", "speed", "radius", "mode", "delay", "yields"}
    if not isinstance(d, dict) or set(d) - keys or not {"path", "speed"} <= set(d):
        raise InvalidArgument(field, "must be an object with path and speed (and radius, mode, delay, yields), "
                                     f"got {d!r}")
    if not isinstance(d.get("yields", False), bool):
        raise InvalidArgument(f"{field}.yields", f"must be true or false, got {d['yields']!r}")
    try:
        return Walker(d["path"], d["speed"], d.get("radius", 0.25), d.get("mode", "once"), d.get("delay", 0.0),
                      d.get("yields", False))
    except InvalidArgument as exc:
        raise InvalidArgument(f"{field}.{exc.field.removeprefix('walker.')}", str(exc).split(": ", 1)[-1]) from None


def walker_to_dict(w) -> dict:
    return {"path": w.path.tolist(), "speed": w.speed, "radius": w.radius, "mode": w.mode, "delay": w.delay,
            "yields": w.yields}


def scenario_fov(params: dict) -> FieldOfView:
    """The FOV a scenario's parameters describe (paper defaults for what they leave out)."""
    return FieldOfView.from_degrees(params.get("fov_radius", 5.0), params.get("dr", 0.2),
                                    params.get("fov_half_angle_deg", 60.0), params.get("dtheta_deg", 1.0))


def scenario_footprint(params: dict) -> Footprint:
    """The body a scenario's parameters describe: ``footprint`` (vertices, or a Nav2 footprint string) or
    ``robot_radius`` (default: the paper's 1 m square)."""
    if "footprint" in params and "robot_radius" in params:
        raise InvalidArgument("params.robot_radius", "give a footprint or a robot_radius, not both")
    fp = params.get("footprint")
    if isinstance(fp, str):
        return Footprint.from_nav2(fp)
    if fp is not None:
        return Footprint(np.array(fp, dtype=float))
    if "robot_radius" in params:
        return Footprint.from_nav2(robot_radius=_number(params["robot_radius"], "params.robot_radius"))
    return Footprint.square(1.0)


def _check_params(params: dict) -> None:
    """Types of the parameter overrides (ranges are checked where the planner configuration is built)."""
    for key in sorted(_PARAMS & set(params) - {"mode", "backend", "policy", "footprint", "kinematics", "lidar",
                                                "bounds"}):
        value = params[key]
        if key in _INTEGER_PARAMS:
            if isinstance(value, bool) or not isinstance(value, int):
                raise InvalidArgument(f"params.{key}", f"must be an integer, got {value!r}")
        elif not (key == "initial_free_radius" and value is None):
            _number(value, f"params.{key}")
    scenario_fov(params)
    scenario_footprint(params)
    if "lidar" in params:
        lidar = params["lidar"]
        keys = {"angle_min", "angle_increment", "count", "range_min", "range_max", "offset", "trusted_range"}
        if not isinstance(lidar, dict) or not {"angle_min", "angle_increment", "count", "range_max"} <= set(lidar) \
                or set(lidar) - keys:
            raise InvalidArgument("params.lidar", f"must be an object with angle_min, angle_increment, count, "
                                                  f"range_max (and range_min, offset, trusted_range), got {lidar!r}")
    if "bounds" in params:
        scenario_bounds(params["bounds"])
    if params.get("kinematics", "car") not in KINEMATICS:
        raise InvalidArgument("params.kinematics", f"must be 'car' or 'diff-drive', got {params['kinematics']!r}")
    if "mode" in params:
        Mode.parse(params["mode"], "params.mode")
    if "backend" in params:
        try:
            Backend(params["backend"])
        except ValueError:
            raise InvalidArgument("params.backend", f"must be one of {[b.value for b in Backend]}, "
                                  f"got {params['backend']!r}") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file (.json, or .toml); errors name the file, the field and the value.

    Examples
    --------
    >>> load_scenario(default_scenario_path()).goal.tolist()
    [26.0, 10.0]
    """
    p = Path(path)
    if p.suffix.lower() not in SUFFIXES:
        raise InvalidArgument(str(p), f"is not a scenario file: the name must end in {' or '.join(SUFFIXES)}")
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InvalidArgument(str(p), f"cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InvalidArgument(str(p), "is not UTF-8 text (a binary file?)") from None
    try:
        doc = tomllib.loads(text) if p.suffix.lower() == ".toml" else json.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InvalidArgument(str(p), f"is not valid {p.suffix.lstrip('.') or 'JSON'}: {exc}") from None
    try:
        return scenario_from_dict(doc, p.parent)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{p}: {exc.field}", str(exc).split(": ", 1)[-1]) from None


def with_params(sc: Scenario, **params) -> Scenario:
    """``sc`` with parameters overridden (``None`` values left out), validated again: types, and the start and
    goal for the body they describe."""
    merged = {**sc.params, **{k: v for k, v in params.items() if v is not None}}
    if params.get("robot_radius") is not None:
        merged.pop("footprint", None)
    if params.get("footprint") is not None:
        merged.pop("robot_radius", None)
    unknown = sorted(set(merged) - _PARAMS)
    if unknown:
        raise InvalidArgument(unknown[0], f"is not a scenario parameter; known: {sorted(_PARAMS)}")
    _check_params(merged)
    out = replace(sc, params=merged)
    validate_start_goal(out.world, out.start, out.goal, scenario_footprint(merged))
    return out


def default_scenario_path() -> Path:
    """The embedded default world used by ``rawsafe run``."""
    return Path(str(resources.files("rawsafe") / "data" / "default_world.json"))


@dataclass(frozen=True)
class Suite:
    """A world and its start–goal pairs (start heading in radians)."""

    name: str
    world: World
    pairs: tuple[tuple[Pose, np.ndarray], ...]
    rrt_iterations: int
    seed: int

    def scenario(self, k: int) -> Scenario:
        """Pair ``k`` as a scenario that ``run_episode`` (or ``rawsafe run FILE --pair K``) runs with the
        defaults (sound mode, memory policy; ``--mode paper --policy paper`` is the paper-faithful RAW)."""
        if not 0 <= k < len(self.pairs):
            raise InvalidArgument("pair", f"must lie in [0, {len(self.pairs) - 1}], got {k}")
        start, goal = self.pairs[k]
        return Scenario(f"{self.name} pair {k}", self.world, start, goal, {})

    def to_dict(self) -> dict:
        return {"name": self.name, "seed": self.seed, "rrt_iterations": self.rrt_iterations,
                "world": world_to_dict(self.world),
                "pairs": [{"start": [s.x, s.y, math.degrees(s.theta)], "goal": g.tolist()} for s, g in self.pairs]}


def suite_from_dict(doc: dict) -> Suite:
    try:
        pairs = tuple((Pose(p["start"][0], p["start"][1], math.radians(p["start"][2])), np.array(p["goal"], float))
                      for p in doc["pairs"])
        return Suite(str(doc["name"]), world_from_dict(doc["world"]), pairs, int(doc["rrt_iterations"]),
                     int(doc["seed"]))
    except (KeyError, TypeError, IndexError) as exc:
        raise InvalidArgument("suite", f"is not a suite file (missing or malformed {exc})") from None


def load_suite(path: str | Path) -> Suite:
    """Read a suite file written by ``write_suite``; errors name the file."""
    p = Path(path)
    try:
        return suite_from_dict(json.loads(p.read_text()))
    except (OSError, json.JSONDecodeError) as exc:
        raise InvalidArgument(str(p), f"cannot be read as a suite file ({exc})") from None
    except InvalidArgument as exc:
        raise InvalidArgument(f"{p}: {exc.field}", str(exc).split(": ", 1)[-1]) from None


def is_suite_file(path: str | Path) -> bool:
    try:
        return "pairs" in json.loads(Path(path).read_text())
    except (OSError, ValueError, TypeError):
        return False


def write_suite(suite: Suite, path: str | Path) -> Path:
    p = Path(path)
    p.write_text(json.dumps(suite.to_dict(), indent=1) + "\n")
    return p


def scenario_bounds(d: object) -> ErrorBounds:
    """A scenario's ``params.bounds`` {pose_m, pose_deg, range_m, tracking_m, decel, latency, odometry,
    obstacle_speed} (each optional, default 0) as ErrorBounds; ``odometry`` is [a_m, b_per_m, c_deg, d_deg_per_m]
    or an object {position_m, position_per_m, heading_deg, heading_deg_per_m, turn_radius_m}."""
    keys = {"pose_m", "pose_deg", "range_m", "tracking_m", "decel", "latency", "odometry", "obstacle_speed"}
    if not isinstance(d, dict) or set(d) - keys:
        raise InvalidArgument("params.bounds", f"must be an object with {', '.join(sorted(keys))}, got {d!r}")
    deg = d.get("pose_deg", 0.0)
    if isinstance(deg, bool) or not isinstance(deg, (int, float)):
        raise InvalidArgument("params.bounds.pose_deg", f"must be a number of degrees, got {deg!r}")
    return ErrorBounds(pose_m=d.get("pose_m", 0.0), pose_rad=math.radians(deg), range_m=d.get("range_m", 0.0),
                       tracking_m=d.get("tracking_m", 0.0), decel=d.get("decel", 0.0),
                       latency=d.get("latency", 0.0), obstacle_speed=d.get("obstacle_speed", 0.0),
                       odometry=None if d.get("odometry") is None else odometry_drift(d["odometry"],
                                                                                     "params.bounds.odometry"))


def odometry_drift(value: object, field: str) -> OdometryDrift:
    """[a_m, b_per_m, c_deg, d_deg_per_m(, turn_radius_m)] or {position_m, position_per_m, heading_deg,
    heading_deg_per_m(, turn_radius_m)}: an odometry drift model (degrees converted to radians)."""
    names = ("position_m", "position_per_m", "heading_deg", "heading_deg_per_m", "turn_radius_m")
    if isinstance(value, dict):
        if set(value) - set(names) or not set(names[:4]) <= set(value):
            raise InvalidArgument(field, f"must have {', '.join(names[:4])} (and optionally turn_radius_m), got "
                                         f"{value!r}")
        value = [value[k] for k in names if k in value]
    if not isinstance(value, (list, tuple)) or len(value) not in (4, 5) or \
            any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise InvalidArgument(field, f"must be 4 or 5 numbers (a m, b m/m, c deg, d deg/m[, turn radius m]), got "
                                     f"{value!r}")
    a, b, c, dd, *rest = value
    return OdometryDrift(a, b, math.radians(c), math.radians(dd), *rest)
