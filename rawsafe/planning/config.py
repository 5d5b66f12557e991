"""The configuration of an episode (paper §V defaults)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..core.footprint import Footprint
from ..core.known_free import SensorAssumption
from ..errors import InvalidArgument
from ..filter.api import DEFAULT_BACKEND, Backend
from ..filter.grid import FieldOfView
from ..io.scenario import Scenario, scenario_footprint, scenario_fov
from ..modes import Mode
from .policy import GOAL_REACHED_M


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of an episode (paper §V defaults).

    ``mode``: :class:`~rawsafe.modes.Mode` ("sound", the default: the ellipse stays in space sensed
    free; "paper" or its alias "raw": the paper-faithful RAW; "awgs": no filter, the paper's baseline).
    """

    mode: Mode = Mode.SOUND
    fov: FieldOfView = FieldOfView()
    sensor_resolution: float = math.radians(0.5)
    footprint: Footprint = field(default_factory=lambda: Footprint.square(1.0))
    dt_max: float = 1.0
    goal_tolerance: float = GOAL_REACHED_M
    max_steps: int = 400
    turning_radius: float = 1.0
    oscillation_window: int = 40
    oscillation_radius: float = 1.0
    backend: Backend = DEFAULT_BACKEND
    #: start each cycle's solve from the previous cycle's ellipse moved into the new frame (same optimum)
    warm_start: bool = False
    #: sound mode: radius (m) of the disc about the start known to be free (the "feasible start")
    initial_free_radius: float = 1.5
    known_free_cell: float = 0.1
    sensor_assumption: SensorAssumption = SensorAssumption()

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

    @classmethod
    def from_scenario(cls, scenario: Scenario, mode: Mode | str | None = None) -> PlannerConfig:
        """The configuration a scenario's parameters describe; ``mode`` overrides the scenario's (default
        sound)."""
        p = dict(scenario.params)
        for key in ("fov_radius", "dr", "fov_half_angle_deg", "dtheta_deg", "footprint"):
            p.pop(key, None)
        res = math.radians(p.pop("sensor_resolution_deg", 0.5))
        chosen = mode or p.pop("mode", Mode.SOUND)
        p.pop("mode", None)
        return cls(mode=chosen, fov=scenario_fov(scenario.params), sensor_resolution=res,
                   footprint=scenario_footprint(scenario.params), **p)
