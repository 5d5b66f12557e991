"""OMPL plans over Reeds–Shepp paths with rawsafe's monitor as its checker; rawsafe certifies the plan."""

import math

import numpy as np
import pytest

pytest.importorskip("ompl")

import ompl.util as ou  # noqa: E402

from rawsafe import Ellipse, Footprint, KnownFree, Pose  # noqa: E402
from rawsafe.core.motion_check import check_motion  # noqa: E402
from rawsafe.ompl import (  # noqa: E402
    EllipseRegion,
    KnownFreeRegion,
    certified_space_information,
    certify_plan,
    plan,
    plan_motions,
)

ou.setLogLevel(ou.LogLevel.LOG_ERROR)
BODY = Footprint.square(1.0)


def _plan(si, start, goal, seconds=5.0):
    return plan(si, Pose(*start), Pose(*goal), seconds=seconds)


def test_rrt_inside_an_ellipse_is_certified_by_the_monitor():
    ou.RNG.setSeed(1)
    region = EllipseRegion(Ellipse.from_axes([5.0, 0.0], [8.0, 3.0], depth=64.0))
    si = certified_space_information(region, BODY, (-5, -5, 15, 5))
    exact, path = _plan(si, (0.0, 0.0, 0.0), (10.0, 0.0, math.pi))
    assert exact
    motions = plan_motions(path.getStates())
    assert motions and certify_plan(region, BODY, motions)
    assert check_motion(region.ellipse, BODY, motions).safe            # the same verdict, the monitor's own
    validator = si._rawsafe[2]
    assert validator.checked > validator.certified > 0                 # it refused motions, and certified some


def test_states_outside_the_region_are_invalid():
    region = EllipseRegion(Ellipse.from_axes([0.0, 0.0], [3.0, 2.0]))
    si = certified_space_information(region, BODY, (-5, -5, 5, 5))
    s = si.getStateSpace().allocState()
    s.setX(0.0), s.setY(0.0), s.setYaw(0.0)
    assert si.isValid(s)
    s.setX(2.9)
    assert not si.isValid(s)                                           # the body pokes out of {f <= 0}


def test_rrt_in_known_free_cells_goes_round_the_unknown():
    """Known free: two discs 10 m apart joined by a corridor north of the straight line, which crosses
    unknown cells; RRT's plan takes the corridor, and every motion sweeps known-free cells only."""
    ou.RNG.setSeed(2)
    known = KnownFree((-6.0, -6.0, 16.0, 6.0), 0.1)
    known.add_disc(np.array([0.0, 0.0]), 3.0)
    known.add_disc(np.array([10.0, 0.0]), 3.0)
    known.add_polygon(np.array([[0.0, 1.0], [10.0, 1.0], [10.0, 4.0], [0.0, 4.0]]))
    region = KnownFreeRegion(known)
    si = certified_space_information(region, BODY, (-6, -6, 16, 6))
    exact, path = _plan(si, (0.0, 0.0, 0.0), (10.0, 0.0, 0.0), seconds=20.0)
    assert exact
    motions = plan_motions(path.getStates())
    assert certify_plan(region, BODY, motions)
    assert max(m.start.y for m in motions) > 1.0                      # it went through the corridor


def test_a_region_must_be_one_of_the_two():
    from rawsafe import InvalidArgument

    with pytest.raises(InvalidArgument, match="region"):
        certified_space_information(Ellipse.from_axes([0, 0], [1, 1]), BODY, (-1, -1, 1, 1))


@pytest.mark.parametrize("name", ["RRTConnect", "PRM", "BITstar", "KPIECE1"])
def test_other_planners_of_the_installed_ompl_plan_and_are_certified(name):
    from rawsafe.ompl import planners

    assert name in planners()
    ou.RNG.setSeed(2)
    region = EllipseRegion(Ellipse.from_axes([5.0, 0.0], [8.0, 3.0], depth=64.0))
    si = certified_space_information(region, BODY, (-5, -5, 15, 5))
    exact, path = plan(si, Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, math.pi), seconds=5.0, planner=name)
    assert exact and certify_plan(region, BODY, plan_motions(path.getStates()))


def test_a_planner_the_installed_ompl_lacks_is_refused_with_the_list():
    from rawsafe import InvalidArgument

    si = certified_space_information(EllipseRegion(Ellipse.from_axes([0.0, 0.0], [3.0, 2.0])), BODY, (-5, -5, 5, 5))
    with pytest.raises(InvalidArgument, match=r"'LazyPRM' is not in the installed OMPL; it offers \[.*'RRTConnect'"):
        plan(si, Pose(0.0, 0.0, 0.0), Pose(1.0, 0.0, 0.0), planner="LazyPRM")


def test_a_certified_space_frees_its_ompl_objects_before_exit():
    """nanobind reports "leaked instances" at exit for OMPL objects still alive; a validator that held its
    SpaceInformation made a cycle through OMPL that Python's collector cannot see, and every run ended so."""
    import subprocess
    import sys

    script = (
        "from rawsafe import Ellipse, Footprint, Pose\n"
        "from rawsafe.ompl import EllipseRegion, certified_space_information, plan\n"
        "region = EllipseRegion(Ellipse.from_axes([0.0, 0.0], [3.0, 2.0]))\n"
        "si = certified_space_information(region, Footprint.square(1.0), (-5, -5, 5, 5))\n"
        "print(plan(si, Pose(0.0, 0.0, 0.0), Pose(1.0, 0.0, 0.0), seconds=0.5)[0])\n"
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[-1] == "True"
    assert "leaked" not in run.stderr, run.stderr
