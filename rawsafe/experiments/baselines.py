"""Baselines from OMPL (paper §V): RRT over Reeds–Shepp paths, and an upper bound on the optimum.

Both plan for the full 1 x 1 m body over ``ReedsSheppStateSpace`` (turning radius in
metres).  States are checked by :class:`~rawsafe.clearance.ClearanceMap` (the same
answer as the ground truth ``World.collides``) and motions by OMPL's discrete motion
validator every ``resolution_m``.  Every returned path is then re-checked at 1 cm
with the ground truth, so a reported length is the length of a path that exists.

The goal is reached within ``goal_tolerance`` (m) of the goal position, as for RAW,
with one of ``GOAL_HEADINGS`` headings (the goal must be a countable set for OMPL's
goal sampling), so any path found is also a path for RAW's goal condition.

OMPL seeds every random generator from one process-wide seed that can be set once,
so each call belongs in a fresh process (``rawsafe reproduce`` runs them so).
Requires the ``ompl`` package (``pip install "rawsafe[experiments]"``).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..core.footprint import Footprint, Pose
from ..world import GROUND_TRUTH_STEP_M, World
from ..world.clearance import ClearanceMap

GOAL_HEADINGS = 16
MOTION_RESOLUTION_M = 0.05
#: A run also stops after this many seconds (a guard; the iteration budget is the stated limit).
WALL_CLOCK_CAP_S = 300.0


@dataclass(frozen=True)
class PlannerRun:
    """One OMPL planner run: solved exactly and verified, its length (m), iterations used and wall time (s)."""

    solved: bool
    length: float | None
    iterations: int
    seconds: float
    verified: bool

    def to_dict(self) -> dict:
        return asdict(self)


def set_seed(seed: int) -> None:
    """Seed OMPL once per process (before any planner exists) and silence its console log."""
    import ompl.util as ou

    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    ou.RNG.setSeed(int(seed))


class _Problem:
    def __init__(self, world: World, footprint: Footprint, start: Pose, goal: np.ndarray, turning_radius: float,
                 goal_tolerance: float, resolution_m: float) -> None:
        import ompl.base as ob

        self.clearance = ClearanceMap(world, footprint)
        self.space = ob.ReedsSheppStateSpace(float(turning_radius))
        bounds = ob.RealVectorBounds(2)
        x0, y0, x1, y1 = world.bounds
        bounds.setLow(0, x0), bounds.setLow(1, y0), bounds.setHigh(0, x1), bounds.setHigh(1, y1)
        self.space.setBounds(bounds)
        self.si = ob.SpaceInformation(self.space)
        cm = self.clearance
        self.si.setStateValidityChecker(lambda s: not cm.collides(s.getX(), s.getY(), s.getYaw()))
        self.si.setStateValidityCheckingResolution(resolution_m / self.space.getMaximumExtent())
        self.si.setup()
        self.start = self._state(start.x, start.y, start.theta)
        self.goal_xy = np.asarray(goal, float)
        self.goal_tolerance = goal_tolerance

    def _state(self, x: float, y: float, yaw: float):
        s = self.space.allocState()
        s.setX(float(x)), s.setY(float(y)), s.setYaw(float(yaw))
        return s

    def definition(self):
        import ompl.base as ob

        pdef = ob.ProblemDefinition(self.si)
        pdef.addStartState(self.start)
        goal = ob.GoalStates(self.si)
        for k in range(GOAL_HEADINGS):
            goal.addState(self._state(*self.goal_xy, -math.pi + 2 * math.pi * k / GOAL_HEADINGS))
        goal.setThreshold(self.goal_tolerance)
        pdef.setGoal(goal)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(self.si))
        return pdef

    def solve(self, planner_name: str, iterations: int, simplify: bool = False) -> PlannerRun:
        import ompl.base as ob
        import ompl.geometric as og

        pdef = self.definition()
        planner = getattr(og, planner_name)(self.si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        used = [0]
        t0 = time.perf_counter()

        def stop() -> bool:  # OMPL's planners test the condition once per iteration
            used[0] += 1
            return used[0] > iterations or time.perf_counter() - t0 > WALL_CLOCK_CAP_S

        planner.solve(ob.PlannerTerminationCondition(stop))
        if not pdef.hasExactSolution():
            return PlannerRun(False, None, min(used[0], iterations), time.perf_counter() - t0, False)
        path = pdef.getSolutionPath()
        if simplify:
            og.PathSimplifier(self.si).simplifyMax(path)
        length = float(path.length())
        ok = self.verify(path)
        return PlannerRun(ok, length, min(used[0], iterations), time.perf_counter() - t0, ok)

    def verify(self, path) -> bool:
        """Ground truth every 1 cm along the path, from the start to within the goal tolerance."""
        import ompl.geometric as og

        first = path.getState(0)
        if path.getStateCount() < 2 or math.hypot(first.getX() - self.start.getX(),
                                                   first.getY() - self.start.getY()) > 1e-9:
            return False
        dense = og.PathGeometric(path)
        dense.interpolate(max(2, math.ceil(path.length() / GROUND_TRUTH_STEP_M) + 1))
        for k in range(dense.getStateCount()):
            s = dense.getState(k)
            if self.clearance.collides(s.getX(), s.getY(), s.getYaw()):
                return False
        end = dense.getState(dense.getStateCount() - 1)
        return math.hypot(end.getX() - self.goal_xy[0], end.getY() - self.goal_xy[1]) <= self.goal_tolerance + 1e-9


def rrt_runs(world: World, footprint: Footprint, start: Pose, goal: np.ndarray, *, runs: int = 10,
             iterations: int = 10_000, turning_radius: float = 1.0, goal_tolerance: float = 0.5,
             resolution_m: float = MOTION_RESOLUTION_M) -> list[PlannerRun]:
    """``runs`` independent OMPL RRT runs (default range) of at most ``iterations`` iterations; raw RRT paths."""
    problem = _Problem(world, footprint, start, goal, turning_radius, goal_tolerance, resolution_m)
    return [problem.solve("RRT", iterations) for _ in range(runs)]


def optimum_upper_bound(world: World, footprint: Footprint, start: Pose, goal: np.ndarray, *,
                        iterations: int = 2_000, turning_radius: float = 1.0, goal_tolerance: float = 0.5,
                        resolution_m: float = MOTION_RESOLUTION_M) -> PlannerRun:
    """The length of a verified path from OMPL's asymptotically optimal Informed RRT*, then shortcut-simplified.

    (OMPL's AORRTC was faster where it worked, but returned a zero-length "solution" on one
    pair and ignored the termination condition on another.)
    """
    problem = _Problem(world, footprint, start, goal, turning_radius, goal_tolerance, resolution_m)
    return problem.solve("InformedRRTstar", iterations, simplify=True)
