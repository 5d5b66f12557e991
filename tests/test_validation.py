"""Bad input gets a typed error that names the field; never a silent 'safe'."""

import math

import numpy as np
import pytest

from rawsafe import Ellipse, FieldOfView, Footprint, InvalidArgument, LocalScene, Pose, check_step


@pytest.mark.parametrize("vertices,needle", [
    ([[0, 0], [1, 0]], "at least 3"),
    ([[0, 0], [1, 0], [2, 0]], "strictly convex"),
    ([[0, 0], [2, 0], [1, 0.2], [1, 2]], "strictly convex"),  # reflex
    ([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], "strictly convex"),  # interior vertex
    ([[0, 0], [1, 0], [0, 1], [1, 1]], "strictly convex"),  # self-intersecting bow tie
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "same point"),
    ([[0, 0], [1, math.nan], [0, 1]], "finite"),
    ([[0, 0], [1e6, 0], [0, 1]], "exceeds"),
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "shape"),
])
def test_bad_footprints(vertices, needle):
    with pytest.raises(InvalidArgument, match=needle) as info:
        Footprint(vertices)
    assert info.value.field == "footprint"


def test_clockwise_footprint_is_accepted_and_reoriented():
    fp = Footprint([[0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5], [0.5, 0.5]])
    assert fp.contains_origin()


@pytest.mark.parametrize("obstacles,needle", [
    ([[1.0, math.inf]], "finite"),
    ([[1.0, 2.0], [1.0, 2.0]], "same point"),
    ([[1e6, 0.0]], "exceeds"),
    ([[1.0, 2.0, 3.0]], "shape"),
    ("abc", "cannot be read"),
])
def test_bad_obstacles(disc9, unit_square, obstacles, needle):
    with pytest.raises(InvalidArgument, match=needle) as info:
        check_step(disc9, unit_square, Pose(0, 0, 0), obstacles)
    assert info.value.field == "obstacles"


def test_bad_pose():
    with pytest.raises(InvalidArgument, match="pose.x"):
        Pose(math.nan, 0, 0)
    with pytest.raises(InvalidArgument, match="pose.theta"):
        Pose(0, 0, math.inf)


@pytest.mark.parametrize("kwargs,field", [
    ({"radius": -1.0}, "fov.radius"),
    ({"dr": 6.0}, "fov.dr"),
    ({"dr": 0.3}, "fov.dr"),  # does not divide 5 m
    ({"half_angle": 3.2}, "fov.half_angle"),
    ({"dtheta": 0.0}, "fov.dtheta"),
])
def test_bad_fov(kwargs, field):
    with pytest.raises(InvalidArgument) as info:
        FieldOfView(**kwargs)
    assert info.value.field == field


def test_bad_scene():
    with pytest.raises(InvalidArgument, match="goal"):
        LocalScene.build([[2.0, 0.0]], goal=[math.nan, 0.0])
    with pytest.raises(InvalidArgument, match="grid"):
        LocalScene(Footprint.square(), [], np.zeros((0, 2)), [1.0, 0.0])


def test_indefinite_or_asymmetric_P_never_reaches_a_verdict():
    for P in ([[1.0, 3.0], [3.0, 1.0]], [[2.0, 0.1], [0.0, 2.0]]):
        with pytest.raises(InvalidArgument, match="P"):
            Ellipse(P, [0.0, 0.0], -9.0)


def test_a_scan_that_repeats_points_is_a_scene_with_each_point_once():
    scene = LocalScene.build([[3.0, 1.0], [2.0, 0.0], [3.0, 1.0], [2.0, 0.0], [4.0, 4.0]], [5.0, 0.0])
    assert scene.obstacles.tolist() == [[3.0, 1.0], [2.0, 0.0], [4.0, 4.0]]
    with pytest.raises(InvalidArgument, match="same point"):
        LocalScene(scene.footprint, [], [[1.0, 1.0], [1.0, 1.0]], [5.0, 0.0])
