"""Scenario files (JSON or TOML): a world, a start pose, a goal, and planner parameter overrides.

JSON::

    {"name": "...", "world": {"bounds": [0, 0, 30, 20],
                              "obstacles": [{"polygon": [[8, 6], [11, 6], [11, 12], [8, 12]]},
                                            {"circle": [18, 9], "radius": 1.5}]},
     "start": [2, 9, 0], "goal": [26, 10],
     "params": {"max_steps": 200, "fov_radius": 5.0, "fov_half_angle_deg": 60, "dr": 0.2, "dtheta_deg": 1}}

``start`` is (x m, y m, heading deg); ``params.footprint`` (optional) the body's vertices [[x, y], ...] in
metres, robot frame (default the 1 m square).  Errors name the file, the field and the value.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import InvalidArgument
from .footprint import Footprint, Pose
from .grid import FieldOfView
from .planner import PlannerConfig, validate_start_goal
from .world import World, world_from_dict, world_to_dict

_PARAMS = {"max_steps", "dt_max", "goal_tolerance", "fov_radius", "fov_half_angle_deg", "dr", "dtheta_deg",
           "sensor_resolution_deg", "mode", "backend", "initial_free_radius", "footprint"}


@dataclass(frozen=True)
class Scenario:
    name: str
    world: World
    start: Pose
    goal: np.ndarray
    params: dict

    def config(self, mode: str | None = None) -> PlannerConfig:
        p = dict(self.params)
        fov = FieldOfView.from_degrees(p.pop("fov_radius", 5.0), p.pop("dr", 0.2), p.pop("fov_half_angle_deg", 60.0),
                                       p.pop("dtheta_deg", 1.0))
        res = math.radians(p.pop("sensor_resolution_deg", 0.5))
        if "footprint" in p:
            p["footprint"] = Footprint(np.array(p["footprint"], dtype=float))
        chosen = mode or p.pop("mode", "sound")
        p.pop("mode", None)
        return PlannerConfig(mode=chosen, fov=fov, sensor_resolution=res, **p)

    def to_dict(self) -> dict:
        return {"name": self.name, "world": world_to_dict(self.world),
                "start": [self.start.x, self.start.y, math.degrees(self.start.theta)],
                "goal": self.goal.tolist(), "params": self.params}


def scenario_from_dict(doc: object) -> Scenario:
    """Build and validate a scenario (start collision-free, goal in free space) from a parsed document."""
    if not isinstance(doc, dict):
        raise InvalidArgument("scenario", f"must be an object, got {type(doc).__name__}")
    for key in ("world", "start", "goal"):
        if key not in doc:
            raise InvalidArgument(key, "is missing")
    world = world_from_dict(doc["world"])
    start = doc["start"]
    if not (isinstance(start, list) and len(start) == 3):
        raise InvalidArgument("start", f"must be [x, y, heading_deg], got {start!r}")
    pose = Pose(start[0], start[1], math.radians(float(start[2])) if isinstance(start[2], (int, float)) else start[2])
    goal = doc["goal"]
    if not (isinstance(goal, list) and len(goal) == 2 and all(isinstance(v, (int, float)) for v in goal)):
        raise InvalidArgument("goal", f"must be [x, y], got {goal!r}")
    params = doc.get("params", {})
    if not isinstance(params, dict) or set(params) - _PARAMS:
        bad = sorted(set(params) - _PARAMS) if isinstance(params, dict) else params
        raise InvalidArgument("params", f"unknown parameter(s) {bad!r}; known: {sorted(_PARAMS)}")
    sc = Scenario(str(doc.get("name", "scenario")), world, pose, np.array(goal, dtype=float), dict(params))
    cfg = sc.config()
    validate_start_goal(world, pose, sc.goal, cfg.footprint)
    return sc


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file (.json, or .toml); errors name the file, the field and the value.

    Examples
    --------
    >>> load_scenario(default_scenario_path()).goal.tolist()
    [26.0, 10.0]
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise InvalidArgument(str(p), f"cannot be read ({exc.strerror})") from None
    try:
        doc = tomllib.loads(text) if p.suffix == ".toml" else json.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InvalidArgument(str(p), f"is not valid {p.suffix.lstrip('.') or 'JSON'}: {exc}") from None
    try:
        return scenario_from_dict(doc)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{p}: {exc.field}", str(exc).split(": ", 1)[-1]) from None


def default_scenario_path() -> Path:
    """The embedded default world used by ``rawsafe run``."""
    return Path(str(resources.files("rawsafe") / "data" / "default_world.json"))
