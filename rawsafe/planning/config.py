"""The configuration of an episode (paper §V defaults)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

from ..core.bounds import EXACT, ErrorBounds
from ..core.footprint import Footprint, Pose
from ..core.known_free import SensorAssumption
from ..core.validate import require_type
from ..errors import InvalidArgument
from ..filter.api import DEFAULT_BACKEND, Backend
from ..filter.grid import FieldOfView
from ..io.scenario import Scenario, scenario_bounds, scenario_footprint, scenario_fov
from ..modes import Mode
from .policy import GOAL_REACHED_M
from .sensing import Lidar, Sensor

#: the known-free cell (m), and the finer one for a body of circumradius under SMALL_BODY_M (m)
KNOWN_FREE_CELL_M = 0.1
FINE_KNOWN_FREE_CELL_M = 0.05
SMALL_BODY_M = 0.5
#: ... and under odometry bounds for a small body: its evidence margins are centimetres, so a cell lost to
#: quantisation at each side of a gap is the larger cost (BARN, worst-case drift: 21 of 30 reached at 0.05 m,
#: 25 at 0.025 m)
ODOMETRY_KNOWN_FREE_CELL_M = 0.025


class Kinematics(StrEnum):
    """How the robot moves: ``car`` (a Reeds–Shepp car: lines and arcs of at least ``turning_radius``, forward
    and in reverse) or ``diff-drive`` (a differential-drive base: lines forward and in reverse, and turns on
    the spot, at most 1 m/s and 1 rad/s)."""

    CAR = "car"
    DIFF_DRIVE = "diff-drive"


class PolicyKind(StrEnum):
    """How waypoints are chosen: ``memory`` (cost-to-go over the map, rawsafe.planning.navigation) or
    ``paper`` (the paper's linear-Q agent, rawsafe.planning.policy)."""

    MEMORY = "memory"
    PAPER = "paper"


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of an episode (paper §V defaults).

    ``mode``: :class:`~rawsafe.modes.Mode` ("sound", the default: every executed motion's swept body stays
    in space sensed free; "paper" or its alias "raw": the paper-faithful RAW, motions inside the ellipse;
    "awgs": no filter, the paper's baseline).  ``policy``: :class:`PolicyKind` ("memory", the default:
    cost-to-go over the accumulated map, ``candidates`` waypoints tried in order, backing out along the
    driven path when none gives a certified motion; "paper": the paper's greedy linear-Q agent, one
    waypoint per cycle).  Sound mode assumes the disc of ``start_region_radius`` about the start is free.

    Pluggable stages (untrusted, so each runs behind the planner's guard: an exception, a scan that breaks
    the contract of :mod:`rawsafe.planning.sensing`, a NaN answer stops the robot with the stage named):
    ``sensor(pose, cycle) -> RangeScan`` (default: the simulated ray caster on the episode's world) and
    ``safety_filter(scene, backend=, warm_start=) -> FilterResult`` (default :func:`rawsafe.filter.safety_filter`);
    the paper's agent is passed to :func:`~rawsafe.planning.run_episode` as ``policy``.
    """

    mode: Mode = Mode.SOUND
    fov: FieldOfView = FieldOfView()
    sensor_resolution: float = math.radians(0.5)
    footprint: Footprint = field(default_factory=lambda: Footprint.square(1.0))
    dt_max: float = 1.0
    goal_tolerance: float = GOAL_REACHED_M
    max_steps: int = 400
    turning_radius: float = 1.0
    kinematics: Kinematics = Kinematics.CAR
    oscillation_window: int = 40
    oscillation_radius: float = 1.0
    backend: Backend = DEFAULT_BACKEND
    #: start each cycle's solve from the previous cycle's ellipse moved into the new frame (same optimum)
    warm_start: bool = False
    #: the "feasible start": the disc of the body's circumradius plus this (m) about the start is assumed free
    #: (room to turn on the spot) ...
    start_free_margin: float = 0.3
    #: ... or, when set, the disc of this radius (m)
    initial_free_radius: float | None = None
    #: side (m) of a known-free cell; None: KNOWN_FREE_CELL_M, or FINE_KNOWN_FREE_CELL_M for a body whose
    #: circumradius is under SMALL_BODY_M (a scan marks a cell only when all of it is shown free, so a gap loses up
    #: to a cell of width on each side: a small robot, in the narrow gaps it is made for, needs finer cells)
    known_free_cell: float | None = None
    sensor_assumption: SensorAssumption = SensorAssumption()
    #: sound mode: refuse a world whose obstacles do not meet ``sensor_assumption``
    #: (rawsafe.world.assumption); False drives anyway, and the log says the guarantee was not shown
    check_sensor_assumption: bool = True
    policy: PolicyKind = PolicyKind.MEMORY
    #: memory policy: waypoints tried per cycle, best first, before backing out
    candidates: int = 8
    #: a waypoint whose certified motion is shorter than this (m) is passed over (no creeping): one
    #: known-free cell; a shorter motion rarely changes what the robot sees or can certify next cycle
    min_step: float = 0.1
    #: the paper's agent drives its one waypoint's certified prefix, however short, unless shorter than
    #: this (m): then it stops.  1 mm is below what a wheel encoder or a localiser resolves, so a shorter
    #: motion is not one a robot can execute, and Delta-T shrinking towards 0 near an obstacle (the paper
    #: mode's ellipse tightening each cycle) would otherwise creep for ever in ever smaller steps
    paper_min_step: float = 1e-3
    #: the lidar's geometry (rays, ranges, its pose on the body, the range the known-free map trusts); None: rays
    #: every ``sensor_resolution`` across ``fov`` from the reference point, trusted to the FOV radius
    lidar: Lidar | None = None
    #: the sensor (None: the simulated one, rawsafe.planning.sensing.RangeSensor, on the episode's world)
    sensor: Sensor | None = None
    #: the SDP safety filter (None: rawsafe.filter.safety_filter)
    safety_filter: Callable | None = None
    #: wall-clock seconds a cycle's filter may take; a later answer is not used (paper mode: stop; sound mode:
    #: no ellipse to rank by).  None: no deadline, so that an episode does not depend on the machine's load
    solver_deadline: float | None = None
    #: sound mode: the pose, range and path-tracking errors the certificates allow (rawsafe.core.bounds);
    #: the default is the exact robot
    bounds: ErrorBounds = EXACT

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", Mode.parse(self.mode))
        try:
            object.__setattr__(self, "backend", Backend(self.backend))
        except ValueError:
            raise InvalidArgument("backend", f"must be one of {[b.value for b in Backend]}, "
                                  f"got {self.backend!r}") from None
        if not 0 < self.dt_max <= 1.0:
            raise InvalidArgument("dt_max", f"must lie in (0, 1] s, got {self.dt_max!r}")
        if not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise InvalidArgument("max_steps", f"must be a positive integer, got {self.max_steps!r}")
        if not self.goal_tolerance > 0:
            raise InvalidArgument("goal_tolerance", f"must be > 0 m, got {self.goal_tolerance!r}")
        try:
            object.__setattr__(self, "kinematics", Kinematics(self.kinematics))
        except ValueError:
            raise InvalidArgument("kinematics", f"must be one of {[k.value for k in Kinematics]}, "
                                  f"got {self.kinematics!r}") from None
        if isinstance(self.turning_radius, bool) or not isinstance(self.turning_radius, (int, float)) or \
                not 1e-3 <= self.turning_radius <= 1e3:
            raise InvalidArgument("turning_radius", f"must be a number of metres in [0.001, 1000], got "
                                  f"{self.turning_radius!r}")
        try:
            object.__setattr__(self, "policy", PolicyKind(self.policy))
        except ValueError:
            raise InvalidArgument("policy", f"must be one of {[k.value for k in PolicyKind]}, "
                                  f"got {self.policy!r}") from None
        for name in ("min_step", "paper_min_step"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= self.dt_max:
                raise InvalidArgument(name, f"must be a number of metres in [0, dt_max], got {v!r}")
        if not isinstance(self.candidates, int) or self.candidates < 1:
            raise InvalidArgument("candidates", f"must be a positive integer, got {self.candidates!r}")
        for name in ("sensor", "safety_filter"):
            if getattr(self, name) is not None and not callable(getattr(self, name)):
                raise InvalidArgument(name, f"must be callable or None, got {getattr(self, name)!r}")
        if self.lidar is not None and not isinstance(self.lidar, Lidar):
            raise InvalidArgument("lidar", f"must be a rawsafe.planning.Lidar or None, got {self.lidar!r}")
        require_type(self.bounds, ErrorBounds, "bounds")
        cell = self.known_free_cell
        if cell is None:
            small = self.footprint.circumradius < SMALL_BODY_M
            fine = ODOMETRY_KNOWN_FREE_CELL_M if self.bounds.odometry is not None else FINE_KNOWN_FREE_CELL_M
            object.__setattr__(self, "known_free_cell", fine if small else KNOWN_FREE_CELL_M)
        elif isinstance(cell, bool) or not isinstance(cell, (int, float)) or not 0.005 <= cell <= 1.0:
            raise InvalidArgument("known_free_cell", f"must be None or a number of metres in [0.005, 1], got {cell!r}")
        d = self.solver_deadline
        if d is not None and (isinstance(d, bool) or not isinstance(d, (int, float)) or not d > 0):
            raise InvalidArgument("solver_deadline", f"must be None or a number of seconds > 0, got {d!r}")

    @property
    def trusted_range(self) -> float:
        """How far (m) the known-free map believes a scan: the lidar's trusted range, else the FOV radius."""
        return self.lidar.trusted(self.sensor_assumption.min_width) if self.lidar is not None else self.fov.radius

    @property
    def start_region_radius(self) -> float:
        """Radius (m) of the disc about the start assumed free."""
        if self.initial_free_radius is not None:
            return float(self.initial_free_radius)
        grown = self.bounds.motion_margin(self.footprint.circumradius, 0.0)
        if self.evidence_bands is not None:     # the start region's cells count grown by the first band
            grown += self.evidence_bands[0]
        return self.footprint.circumradius + grown + self.start_free_margin

    @property
    def evidence_bands(self) -> tuple[float, ...] | None:
        """Under odometry bounds, the known-free map's evidence margins (m, rawsafe.core.drift) for this robot's
        body and longest certified motion: circumradius, one cycle's path, the stopping distance at 1 m/s and
        tracking."""
        drift = self.bounds.odometry
        if drift is None:
            return None
        stop = 1.0 / (2 * self.bounds.decel) if self.bounds.decel > 0 else 0.0
        return drift.bands(self.footprint.circumradius, self.footprint.circumradius + self.dt_max + stop
                           + self.bounds.tracking_m)

    def assumptions(self, start: Pose) -> dict:
        """What the mode's safety claim rests on, stated for the summary and the step log (units in the keys).

        Sound mode: the start region (a disc about the start, m) is free, and obstacles satisfy the sensor
        assumption S(alpha, w) (``rawsafe.core.known_free``), under which a scan shows the cells between
        neighbouring rays free.  Paper mode: the paper's conditions, sufficient only if everything inside
        each ellipse was sensed (the counterexamples in ``property_tests/counterexamples`` break it).
        AWGS: no claim."""
        if self.mode == Mode.AWGS:
            return {"claim": "none (no safety filter)"}
        if self.mode == Mode.PAPER:
            return {"claim": "the paper's: body corners inside successive ellipses with the level-set gap",
                    "holds_if": "everything inside each ellipse was sensed"}
        a = self.sensor_assumption
        return {"claim": "every executed motion's swept body lies in cells shown free",
                "error_bounds": self.bounds.describe(),
                "start_region": {"centre_m": [start.x, start.y], "radius_m": self.start_region_radius,
                                 "stated_by": "initial_free_radius" if self.initial_free_radius is not None
                                 else "footprint circumradius + start_free_margin"},
                "world_meets_sensor_assumption": "checked" if self.check_sensor_assumption else "not checked",
                "sensor": {"min_corner_angle_deg": math.degrees(a.min_corner_angle), "min_width_m": a.min_width,
                           "ray_gap_at_fov_radius_m": 2 * self.fov.radius * math.sin(self.sensor_resolution / 2)}
                if self.lidar is None else
                {"min_corner_angle_deg": math.degrees(a.min_corner_angle), "min_width_m": a.min_width,
                 "trusted_range_m": self.trusted_range, "lidar_range_max_m": self.lidar.range_max,
                 "lidar_offset": list(self.lidar.offset)}}

    @classmethod
    def from_scenario(cls, scenario: Scenario, mode: Mode | str | None = None,
                      policy: PolicyKind | str | None = None) -> PlannerConfig:
        """The configuration a scenario's parameters describe; ``mode`` and ``policy`` override the
        scenario's (defaults: sound, memory)."""
        p = dict(scenario.params)
        fov = scenario_fov(scenario.params)
        if "min_width" in p:
            p["sensor_assumption"] = SensorAssumption(min_width=float(p.pop("min_width")))
        if "lidar" in p:
            d = p.pop("lidar")
            p["lidar"] = Lidar(**{**d, **({"offset": tuple(d["offset"])} if "offset" in d else {})})
            if not {"fov_radius", "dr", "fov_half_angle_deg", "dtheta_deg"} & set(p):   # waypoints where it sees
                fov = p["lidar"].waypoint_fov(p.get("sensor_assumption", SensorAssumption()).min_width)
        if "bounds" in p:
            p["bounds"] = scenario_bounds(p.pop("bounds"))
        for key in ("fov_radius", "dr", "fov_half_angle_deg", "dtheta_deg", "footprint", "robot_radius"):
            p.pop(key, None)
        res = math.radians(p.pop("sensor_resolution_deg", 0.5))
        chosen = mode or p.pop("mode", Mode.SOUND)
        chosen_policy = policy or p.pop("policy", PolicyKind.MEMORY)
        p.pop("mode", None)
        p.pop("policy", None)
        return cls(mode=chosen, policy=chosen_policy, fov=fov, sensor_resolution=res,
                   footprint=scenario_footprint(scenario.params), **p)

