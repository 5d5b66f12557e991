"""Sound mode: sensed-free cells are free, the frontier check is exact, and the planner stays in known space."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from rawsafe import Circle, Ellipse, Polygon, Pose, World
from rawsafe.core.known_free import KnownFree, SensorAssumption
from rawsafe.errors import InvalidArgument
from rawsafe.io import load_scenario
from rawsafe.planning import PlannerConfig, run_episode
from rawsafe.planning.sensing import RangeSensor
from rawsafe.world import obstacle_distance

COUNTEREXAMPLES = Path(__file__).parent.parent / "property_tests" / "counterexamples"


def _boxes_and_discs(rng):
    obstacles = []
    for _ in range(8):
        c = rng.uniform(2, 18, 2)
        if rng.random() < 0.5:
            obstacles.append(Circle(c, rng.uniform(0.3, 1.5)))
        else:
            w, h = rng.uniform(0.2, 3, 2)
            a = rng.uniform(0, math.pi)
            R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            obstacles.append(Polygon((np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2) @ R.T + c))
    return World((0, 0, 20, 20), tuple(obstacles))


def test_every_cell_marked_known_is_free():
    """Worlds of boxes (90 degree corners, >= 0.2 m wide) and discs satisfy S(20 deg, 5 cm)."""
    rng = np.random.default_rng(11)
    sensor = RangeSensor()
    marked = 0
    for _ in range(12):
        world = _boxes_and_discs(rng)
        known = KnownFree((0, 0, 20, 20), 0.1)
        for _ in range(6):
            pose = Pose(*rng.uniform(1, 19, 2), rng.uniform(-math.pi, math.pi))
            if obstacle_distance(world, pose.position[None])[0] < 0.2:
                continue
            known.add_scan(pose.position, pose.theta, sensor.ray_angles, sensor.ranges(world, pose), 5.0)
        i, j = np.nonzero(known.known)
        centres = known.origin + known.cell * (np.stack([i, j], 1) + 0.5)
        # a cell is free when its centre is farther than half its diagonal from every obstacle
        assert (obstacle_distance(world, centres) > known.cell / math.sqrt(2)).all()
        marked += len(i)
    assert marked > 10_000


def _falsely_free(known, world):
    i, j = np.nonzero(known.known)
    centres = known.origin + known.cell * (np.stack([i, j], 1) + 0.5)
    return int((obstacle_distance(world, centres) <= known.cell / math.sqrt(2)).sum())


def test_without_the_corner_margin_a_sharp_spike_between_rays_is_marked_free():
    """The margin is needed: a 4-degree spike whose tip pokes between two rays is called free without it."""
    sensor = RangeSensor()
    pose = Pose(0.0, 0.0, 0.0)
    mid = 0.5 * (sensor.ray_angles[120] + sensor.ray_angles[121])   # between the two rays at the heading
    ray = np.array([math.cos(mid), math.sin(mid)])
    side = np.array([-ray[1], ray[0]])
    spike = Polygon([3.0 * ray, 6.0 * ray - 0.1 * side, 6.0 * ray + 0.1 * side])
    world = World((-10, -10, 10, 10), (spike,))
    ranges = sensor.ranges(world, pose)
    assert ranges[120] > 3.0 and ranges[121] > 3.0   # neither ray sees the tip
    careless = KnownFree((-10, -10, 10, 10), 0.02, SensorAssumption(math.radians(179.9)))
    careful = KnownFree((-10, -10, 10, 10), 0.02, SensorAssumption(math.radians(3.0)))
    for k in (careless, careful):
        k.add_scan(pose.position, pose.theta, sensor.ray_angles, ranges, 5.0)
    assert _falsely_free(careless, world) > 0 and _falsely_free(careful, world) == 0


def _random_ellipse(rng):
    L = rng.normal(size=(2, 2))
    P = L @ L.T + np.eye(2) * rng.uniform(1.0, 3.0)
    c = rng.uniform(3, 7, 2)
    q = -2 * P @ c
    return Ellipse(P, q, float(c @ P @ c - rng.uniform(0.5, 6.0)))


def test_frontier_check_is_exact_against_dense_sampling():
    rng = np.random.default_rng(5)
    known = KnownFree((0, 0, 10, 10), 0.25)
    known.add_disc(np.array([5.0, 5.0]), 2.2)
    cells = known.frontier(np.array([0.0, 0.0]), np.array([10.0, 10.0]))
    s = np.linspace(0, 0.25, 26)
    offsets = np.stack(np.meshgrid(s, s), -1).reshape(-1, 2)
    verdicts = set()
    for _ in range(60):
        e = _random_ellipse(rng)
        check, met = known.ellipse_clear(e)
        samples = (cells[:, None, :] + offsets[None]).reshape(-1, 2)
        sampled_hit = (e(samples) <= 0).any()
        if sampled_hit:
            assert not check.passed
        if not check.passed:
            # every reported cell really meets the ellipse (up to the sampling resolution)
            for ll in met:
                assert e(ll + offsets).min() <= 0.25 * np.abs(2 * e.P @ (ll + 0.125) + e.q).sum() + 1e-9
        verdicts.add(check.passed)
    assert verdicts == {True, False}


def test_sound_mode_avoids_the_unseen_wall_that_the_paper_mode_hits():
    sc = load_scenario(COUNTEREXAMPLES / "unseen_wall_turning.json")
    res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "sound"))
    assert res.status != "collided"
    executed = [s for s in res.steps if s.safe]
    assert executed and all(s.known_free["passed"] for s in executed)


def test_sound_mode_refuses_a_start_whose_assumed_free_disc_is_not_free():
    sc = load_scenario(COUNTEREXAMPLES / "reverse_into_unseen.json")   # the file states a smaller region
    default = dataclasses.replace(sc, params={k: v for k, v in sc.params.items() if k != "initial_free_radius"})
    with pytest.raises(InvalidArgument, match="start_free_margin: the assumed free start disc"):
        run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(default, "sound"))


def test_range_min_is_the_minimum_of_each_range():
    from rawsafe.core.known_free import _range_min

    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 240, 241):
        values = rng.uniform(0, 5, n)
        first = rng.integers(0, n, 300)
        last = np.clip(first + rng.integers(-2, n, 300), 0, n - 1)
        want = [values[f:e + 1].min() if e >= f else np.inf for f, e in zip(first, last, strict=True)]
        assert _range_min(values, first, last).tolist() == want


def test_the_sector_box_holds_the_sector():
    """Cells are marked only inside the scan's sector; the box the marking looks in holds all of it."""
    from rawsafe.core.known_free import _sector_box

    rng = np.random.default_rng(4)
    for _ in range(200):
        sensor, a0 = rng.uniform(-50, 50, 2), rng.uniform(-10, 10)
        a1, radius = a0 + rng.uniform(0, 2 * math.pi - 1e-6), rng.uniform(0.1, 30)
        lo, hi = _sector_box(sensor, a0, a1, radius)
        t, r = rng.uniform(a0, a1, 2000), radius * np.sqrt(rng.uniform(0, 1, 2000))
        pts = sensor + np.stack([r * np.cos(t), r * np.sin(t)], 1)
        pts = np.vstack([pts, sensor + radius * np.stack([np.cos(np.linspace(a0, a1, 500)),
                                                          np.sin(np.linspace(a0, a1, 500))], 1)])
        assert (pts >= lo).all() and (pts <= hi).all()


def test_a_full_circle_marks_the_same_cells_as_two_whole_passes(monkeypatch):
    """The second pass of a full-circle scan looks only where the first cannot mark: on random worlds, poses
    and ray starts it marks exactly the cells that two passes over the whole range box mark (the seam's own
    cells included: the first pass alone leaves some)."""
    from rawsafe.planning.sensing import Lidar

    rng = np.random.default_rng(4)
    seam_cells = 0
    for k in range(9):              # rays from -pi (the seam behind), from 0 (a LaserScan's: in front), from 2
        lidar = Lidar(angle_min=(-math.pi, 0.0, 2.0)[k % 3], angle_increment=math.radians(0.5), count=720,
                      range_max=5.0)
        sensor = RangeSensor(lidar=lidar)
        world = World((-12, -12, 12, 12), tuple(Circle(rng.uniform(-8, 8, 2), float(rng.uniform(0.3, 1.2)))
                                                 for _ in range(25)))
        pose = Pose(*rng.uniform(-3, 3, 2), float(rng.uniform(-math.pi, math.pi)))
        ranges = sensor.ranges(world, pose)
        maps = []
        for whole in (False, True):
            known = KnownFree((-12, -12, 12, 12), 0.1)
            if whole:
                real = known._add_arc
                monkeypatch.setattr(known, "_add_arc", lambda *a, real=real: real(*a[:5], None, a[6]))
            known.add_scan(pose.position, pose.theta, lidar.ray_angles, ranges, 5.0, full_circle=True)
            maps.append(known.known.copy())
        front = KnownFree((-12, -12, 12, 12), 0.1)
        front.add_scan(pose.position, pose.theta, lidar.ray_angles, ranges, 5.0)
        seam_cells += int((maps[1] & ~front.known).sum())
        assert (maps[0] == maps[1]).all()
    assert seam_cells > 0


def test_a_full_circle_marks_the_same_cells_wherever_its_rays_start():
    """The same 720 rays listed from -pi, from 0 (a LaserScan's, the seam straight ahead) or from 61.5 deg mark
    the same cells -- the cells across the robot's heading included, which two passes once both left unknown
    (the first pass's seam lay ahead, the second's wrap of bearings too)."""
    from rawsafe.planning.sensing import Lidar

    rng = np.random.default_rng(5)
    inc = math.radians(0.5)
    for _ in range(4):
        world = World((-12, -12, 12, 12), tuple(Circle(rng.uniform(-8, 8, 2), float(rng.uniform(0.3, 1.2)))
                                                 for _ in range(20)))
        pose = Pose(*rng.uniform(-3, 3, 2), float(rng.uniform(-math.pi, math.pi)))
        maps = []
        for first in (-360, 0, 123):
            lidar = Lidar(angle_min=first * inc, angle_increment=inc, count=720, range_max=5.0)
            ranges = RangeSensor(lidar=lidar).ranges(world, pose)
            known = KnownFree((-12, -12, 12, 12), 0.1)
            known.add_scan(pose.position, pose.theta, lidar.ray_angles, ranges, 5.0, full_circle=True)
            maps.append(known.known.copy())
        assert (maps[0] == maps[1]).all() and (maps[0] == maps[2]).all()
    open_world = KnownFree((-12, -12, 12, 12), 0.1)
    lds = Lidar(angle_min=0.0, angle_increment=inc, count=720, range_max=5.0)
    open_world.add_scan(np.array([0.03, 0.02]), 0.7, lds.ray_angles, np.full(720, np.inf), 4.0, full_circle=True)
    ahead = [open_world.known[tuple(np.floor((d * np.array([math.cos(0.7), math.sin(0.7)]) - open_world.origin)
                                             / 0.1).astype(int))] for d in np.arange(0.5, 3.9, 0.1)]
    assert all(ahead)
