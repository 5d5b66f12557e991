import json
import math

import numpy as np
import pytest

from rawsafe import Footprint, InvalidArgument, Pose
from rawsafe.io import load_scenario
from rawsafe.planning.sensing import RangeSensor
from rawsafe.world import Circle, Polygon, World, motion_collides

L_SHAPE = Polygon([[2, 10], [6, 10], [6, 11], [3, 11], [3, 14], [2, 14]])
WORLD = World((0, 0, 20, 20), (Polygon([[5, 5], [8, 5], [8, 8], [5, 8]]), Circle([12, 12], 1.0), L_SHAPE))


@pytest.mark.parametrize("pose,hit", [
    (Pose(1, 1, 0), False), (Pose(4.6, 6, 0.3), True), (Pose(10.6, 12, 0), True), (Pose(10.4, 12, 0), False),
    (Pose(2.5, 12, 0), True),  # inside the non-convex L
    (Pose(4.0, 12.5, 0), False),  # in the L's notch
    (Pose(0.4, 5, 0), True),  # leaves the bounds
])
def test_ground_truth_collisions(pose, hit):
    assert WORLD.collides(Footprint.square(), pose) == hit


def test_motion_collision_is_found_along_the_way():
    from rawsafe import LineMotion

    m = LineMotion(Pose(3.0, 6.5, 0.0), 6.0)  # drives through the square obstacle and out
    hit = motion_collides(WORLD, Footprint.square(), [m])
    assert hit is not None and 4.4 <= hit.x <= 4.6


@pytest.mark.parametrize("vertices,needle", [
    ([[0, 0], [1, 0]], "at least 3"), ([[0, 0], [1, 0], [2, 0]], "degenerate"),
    ([[0, 0], [3, 0], [0, 2], [2, 3]], "cross"),
])
def test_bad_polygons(vertices, needle):
    with pytest.raises(InvalidArgument, match=needle):
        Polygon(vertices)


def test_sensor_occlusion_and_range():
    near = Polygon([[3, -1], [3.5, -1], [3.5, 1], [3, 1]])
    far = Polygon([[4.5, -3], [4.8, -3], [4.8, 3], [4.5, 3]])
    world = World((-10, -10, 40, 40), (near, far))
    pts = RangeSensor().scan(world, Pose(0, 0, 0))
    shadow = np.abs(pts[:, 1]) < 0.9 * 4.5 / 3  # rays that the near block covers
    assert shadow.sum() > 20 and np.all(pts[shadow, 0] <= 3.0 + 1e-9)  # behind it nothing is seen
    assert np.any(pts[:, 0] >= 4.5 - 1e-9)  # the far wall is seen beside the near block
    assert np.all(np.hypot(*pts.T) <= 5.0 + 1e-9)
    assert np.all(np.abs(np.arctan2(pts[:, 1], pts[:, 0])) <= math.radians(60) + 1e-9)
    turned = RangeSensor().scan(world, Pose(0, 0, math.pi))  # looking away: nothing in range
    assert len(turned) == 0


def test_scenario_errors_name_file_and_field(tmp_path):
    doc = {"world": {"bounds": [0, 0, 10, 10], "obstacles": [{"circle": [5, 5], "radius": -1}]},
           "start": [1, 1, 0], "goal": [8, 8]}
    f = tmp_path / "s.json"
    f.write_text(json.dumps(doc))
    with pytest.raises(InvalidArgument, match=r"s\.json: world\.obstacles\[0\]") as info:
        load_scenario(f)
    assert "radius" in str(info.value)
    doc["world"]["obstacles"] = []
    for key, value, needle in (("start", [0.2, 1, 0], "start"), ("goal", [11, 5], "goal"),
                               ("params", {"warp": 9}, "params"), ("params", {"fov_half_angle_deg": 190}, "half_angle"),
                               ("params", {"fov_radius": -1}, "radius"), ("params", {"dr": 6.0}, "dr"),
                               ("params", {"mode": "teleport"}, "mode")):
        bad = {**doc, key: value}
        f.write_text(json.dumps(bad))
        with pytest.raises(InvalidArgument, match=needle):
            load_scenario(f)
    f2 = tmp_path / "s.toml"
    f2.write_text('start = [1, 1, 0]\ngoal = [8, 8]\n[world]\nbounds = [0, 0, 10, 10]\n')
    assert load_scenario(f2).goal.tolist() == [8.0, 8.0]


def _scattered(rng, n, span):
    """n obstacles strewn over [0, span]^2: boxes, triangles, discs, and a few long walls across many buckets."""
    out = []
    for _ in range(n):
        c, kind = rng.uniform(0, span, 2), rng.integers(4)
        if kind == 0:
            out.append(Circle(c, rng.uniform(0.05, 0.6)))
        elif kind == 1:
            out.append(Polygon(c + rng.uniform(0.05, 0.8, 2) * [[-1, -1], [1, -1], [1, 1], [-1, 1]]))
        elif kind == 2:
            a = rng.uniform(0, 2 * math.pi) + np.array([0, 2.1, 4.2])
            out.append(Polygon(c + rng.uniform(0.1, 0.7) * np.stack([np.cos(a), np.sin(a)], 1)))
        else:
            out.append(Polygon(c + [[0, 0], [rng.uniform(3, 9), 0.1], [rng.uniform(3, 9), 0.3], [0, 0.2]]))
    return out


@pytest.mark.parametrize("span", [20.0, 6000.0])
def test_the_obstacle_index_answers_as_scanning_every_obstacle_does(span):
    """Ground truth, point queries, the simulated lidar and clearance through the bucket index equal the same
    questions asked of every obstacle (the index disabled), on worlds of hundreds of obstacles -- and on one so
    large that its buckets grow past BUCKET_M."""
    from rawsafe.world.clearance import obstacle_distance

    rng = np.random.default_rng(3)
    fp = Footprint.rectangle(0.6, 0.4)
    sensor = RangeSensor()
    for _ in range(3):
        world = World((0.0, 0.0, span, span), tuple(_scattered(rng, 300, span if span < 100 else 40.0)))
        every = World(world.bounds, world.obstacles)
        object.__setattr__(every, "near", lambda lo, hi, w=every: list(range(len(w.obstacles))))
        for _ in range(150):
            pose = Pose(*rng.uniform(0, min(span, 40.0), 2), rng.uniform(-math.pi, math.pi))
            assert world.collides(fp, pose) == every.collides(fp, pose)
            assert world.point_is_free(pose.position) == every.point_is_free(pose.position)
        for _ in range(10):
            pose = Pose(*rng.uniform(0, min(span, 40.0), 2), rng.uniform(-math.pi, math.pi))
            assert np.array_equal(sensor.ranges(world, pose), sensor.ranges(every, pose))
            d = obstacle_distance(every, pose.position[None])[0]
            assert obstacle_distance(world, pose.position[None], within=2.0)[0] == min(d, 2.0)
