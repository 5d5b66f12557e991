"""Worlds to and from shapely geometries."""

import math

import numpy as np
import pytest

shapely = pytest.importorskip("shapely")

from shapely.geometry import LineString, MultiPolygon, Point  # noqa: E402
from shapely.geometry import Polygon as SPolygon  # noqa: E402

from rawsafe import Footprint, InvalidArgument, Pose  # noqa: E402
from rawsafe.planning import PlannerConfig, run_episode  # noqa: E402
from rawsafe.world import Circle, Polygon, World  # noqa: E402
from rawsafe.world.shapely_io import world_from_shapely, world_to_shapely  # noqa: E402


def test_polygons_come_in_and_the_rest_is_reported():
    ring = SPolygon([(0, 0), (4, 0), (4, 4), (0, 4)], holes=[[(1, 1), (3, 1), (3, 3), (1, 3)]])
    parts = MultiPolygon([SPolygon([(6, 0), (7, 0), (7, 1)]), SPolygon([(6, 3), (7, 3), (7, 4), (6, 4)])])
    world, skipped = world_from_shapely([ring, parts, LineString([(0, 6), (3, 6)]), Point(5, 5).buffer(0.5)])
    assert len(world.obstacles) == 4 and all(isinstance(o, Polygon) for o in world.obstacles)
    assert world.bounds == (-1.0, -1.0, 8.0, 6.5)
    assert any("hole(s) taken as solid" in s for s in skipped) and any("LineString has no area" in s for s in skipped)
    assert world.collides(Footprint.square(0.5), Pose(2, 2, 0))   # inside the hole: solid
    with pytest.raises(InvalidArgument, match=r"geometries\[0\]"):
        world_from_shapely([[(0, 0), (1, 0), (1, 1)]])
    with pytest.raises(InvalidArgument, match="no polygon"):
        world_from_shapely([LineString([(0, 0), (1, 1)])])


def test_worlds_go_out_with_discs_contained_and_a_planner_runs_on_the_round_trip():
    world = World((-2, -2, 20, 12), (Polygon([[6, 0], [7, 0], [7, 5], [6, 5]]), Circle([12.0, 6.0], 1.5)))
    shapes = world_to_shapely(world)
    assert shapes[0].equals(SPolygon([(6, 0), (7, 0), (7, 5), (6, 5)]))
    assert shapes[1].contains(Point(12.0, 6.0).buffer(1.5 * (1 - 1e-9), quad_segs=64))
    assert math.isclose(shapes[1].area, 64 * 1.5**2 * math.tan(math.pi / 64), rel_tol=1e-9)
    back, skipped = world_from_shapely(shapes, bounds=world.bounds)
    assert skipped == [] and len(back.obstacles) == 2
    res = run_episode(back, Pose(0, 2, 0), np.array([16.0, 2.0]), PlannerConfig(max_steps=40))
    assert res.status == "reached" and res.collision_pose is None
