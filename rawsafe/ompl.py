"""OMPL's planners with rawsafe's monitor as their collision checker: OMPL plans, rawsafe certifies.

``certified_space_information(region, footprint, bounds, turning_radius)`` gives an OMPL
``SpaceInformation`` over ``ReedsSheppStateSpace`` whose state validity checker and motion validator
are rawsafe's exact checks against a region known to be safe:

* ``EllipseRegion(ellipse)`` -- the body inside {f <= 0} of a world-frame ellipse (``check_motion``:
  every footprint vertex at f <= 0 along the motion, decided exactly);
* ``KnownFreeRegion(known)`` -- the swept body inside known-free cells (``KnownFree.motion_clear``).

The motion OMPL asks about, from state s1 to s2, is certified as rawsafe's own time-optimal Reeds–Shepp
path between them (``rawsafe.planning.shortest_path``); where its length differs from OMPL's distance
(the two libraries would drive different paths) the motion is refused.  ``plan_motions`` turns a
solution path into those motions -- what the robot should drive -- and ``certify_plan`` re-checks the
whole chain in one monitor verdict; ``plan`` runs an OMPL planner (RRT by default) on such a
space.  Needs the ``experiments`` extra (OMPL's Python wheels).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise

from ._extras import require
from .core.ellipse import Ellipse
from .core.footprint import Footprint, Pose
from .core.known_free import KnownFree
from .core.motion import LineMotion, Motion
from .core.motion_check import check_motion
from .errors import InvalidArgument
from .planning.reeds_shepp import shortest_path

#: OMPL's distance and rawsafe's Reeds–Shepp length must agree this closely (m, relative) for a motion
#: to be certified as the path OMPL plans with
LENGTH_AGREEMENT = 1e-9


@dataclass(frozen=True)
class EllipseRegion:
    """The safe region {f <= 0} of an ellipse in the world frame (the paper's Psi_t)."""

    ellipse: Ellipse

    def clear(self, footprint: Footprint, motions: Sequence[Motion]) -> bool:
        return check_motion(self.ellipse, footprint, list(motions)).safe


@dataclass(frozen=True)
class KnownFreeRegion:
    """The cells a sensor has shown free (the sound mode's region)."""

    known: KnownFree

    def clear(self, footprint: Footprint, motions: Sequence[Motion]) -> bool:
        return self.known.motion_clear(footprint, list(motions)).passed


def certified_space_information(region: EllipseRegion | KnownFreeRegion, footprint: Footprint,
                                bounds: tuple[float, float, float, float], turning_radius: float = 1.0):
    """An ``ompl.base.SpaceInformation`` over ``ReedsSheppStateSpace(turning_radius)`` (m) within ``bounds``
    (xmin, ymin, xmax, ymax, m) whose validity checker and motion validator are rawsafe's (module docstring)."""
    require("experiments")
    import ompl.base as ob

    if not isinstance(region, (EllipseRegion, KnownFreeRegion)):
        raise InvalidArgument("region", f"must be an EllipseRegion or a KnownFreeRegion, got {type(region).__name__}")
    space = ob.ReedsSheppStateSpace(float(turning_radius))
    box = ob.RealVectorBounds(2)
    box.setLow(0, float(bounds[0])), box.setLow(1, float(bounds[1]))
    box.setHigh(0, float(bounds[2])), box.setHigh(1, float(bounds[3]))
    space.setBounds(box)
    si = ob.SpaceInformation(space)
    checker = _validity_checker(ob)(si, region, footprint)
    validator = _motion_validator(ob)(si, region, footprint, float(turning_radius))
    si.setStateValidityChecker(checker)
    si.setMotionValidator(validator)
    si.setup()
    si._rawsafe = (space, checker, validator)      # OMPL holds raw pointers: keep the Python objects alive
    return si


def planners() -> list[str]:
    """The geometric planners the installed OMPL offers (``ompl.geometric``'s Planner classes), sorted."""
    import ompl.base as ob
    import ompl.geometric as og

    return sorted(n for n in dir(og) if isinstance(getattr(og, n), type) and issubclass(getattr(og, n), ob.Planner))


def plan(si, start: Pose, goal: Pose, *, seconds: float = 5.0, goal_tolerance: float = 0.3, planner: str = "RRT"):
    """Run an OMPL geometric planner (``ompl.geometric.<planner>``, any of :func:`planners`: RRT, RRTConnect,
    PRM, BITstar, ...) on ``si`` from ``start`` to ``goal`` (within ``goal_tolerance`` in OMPL's Reeds–Shepp
    distance) for at most ``seconds``.  Returns (whether an exact solution was found, the solution path or
    None).  A planner the installed OMPL does not have is an InvalidArgument that lists the ones it has."""
    import ompl.base as ob
    import ompl.geometric as og

    offered = planners()
    if planner not in offered:
        raise InvalidArgument("planner", f"{planner!r} is not in the installed OMPL; it offers {offered}")

    states = []
    for p in (start, goal):
        s = si.getStateSpace().allocState()
        s.setX(p.x), s.setY(p.y), s.setYaw(p.theta)
        si.getStateSpace().enforceBounds(s)     # a yaw of pi lies outside SO(2)'s [-pi, pi): goal trees refuse it
        states.append(s)
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(states[0], states[1], float(goal_tolerance))
    solver = getattr(og, planner)(si)
    solver.setProblemDefinition(pdef)
    solver.setup()
    solver.solve(float(seconds))
    exact = bool(pdef.hasExactSolution())
    return exact, pdef.getSolutionPath() if exact else None


def pose_of(state) -> Pose:
    """A ReedsSheppStateSpace state as a rawsafe Pose (x, y in m, yaw in rad)."""
    return Pose(state.getX(), state.getY(), state.getYaw())


def plan_motions(states: Sequence, turning_radius: float = 1.0) -> list[Motion]:
    """The motions to drive along a solution path's states (``path.getStates()``): rawsafe's Reeds–Shepp
    paths between consecutive states, the ones the motion validator certified."""
    poses = [pose_of(s) for s in states]
    return [m for a, b in pairwise(poses) for m in shortest_path(a, b, turning_radius).motions()]


def certify_plan(region: EllipseRegion | KnownFreeRegion, footprint: Footprint, motions: Sequence[Motion]) -> bool:
    """The whole chain of motions in one check of ``region`` (an empty plan is a zero-length motion)."""
    return region.clear(footprint, list(motions))


def _validity_checker(ob):
    class RawsafeValidityChecker(ob.StateValidityChecker):
        """A state is valid when the body at its pose lies in the region (a zero-length motion's check)."""

        def __init__(self, si, region, footprint: Footprint) -> None:
            super().__init__(si)
            self.region, self.footprint = region, footprint

        def isValid(self, state) -> bool:
            return self.region.clear(self.footprint, [LineMotion(pose_of(state), 0.0)])

    return RawsafeValidityChecker


def _motion_validator(ob):
    class RawsafeMotionValidator(ob.MotionValidator):
        """A motion is valid when rawsafe's Reeds–Shepp path between its states (as long as OMPL's) is clear."""

        def __init__(self, si, region, footprint: Footprint, turning_radius: float) -> None:
            super().__init__(si)
            # the space, not si: si owns this validator, and a reference back to si is a cycle the
            # garbage collector cannot see through OMPL, left alive at exit (nanobind's "leaked instances")
            self.space = si.getStateSpace()
            self.region, self.footprint, self.turning_radius = region, footprint, turning_radius
            self.checked = self.certified = 0

        def checkMotion(self, s1, s2, *last_valid) -> bool:
            self.checked += 1
            path = shortest_path(pose_of(s1), pose_of(s2), self.turning_radius)
            ompl_length = self.space.distance(s1, s2)
            same = abs(path.length - ompl_length) <= LENGTH_AGREEMENT * max(1.0, ompl_length)
            ok = same and self.region.clear(self.footprint, path.motions() or [LineMotion(pose_of(s1), 0.0)])
            if not ok and last_valid:   # the variant that reports how far the motion is valid: not past s1
                last_valid[0].first = s1
                last_valid[0].second = 0.0
            self.certified += ok
            return ok

    return RawsafeMotionValidator
