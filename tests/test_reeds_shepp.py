import math

import numpy as np
import pytest

from rawsafe import Ellipse, Footprint, Pose, check_motion
from rawsafe.planning.reeds_shepp import shortest_path


def random_pose(rng, spread=8.0):
    return Pose(*rng.uniform(-spread, spread, 2), rng.uniform(-math.pi, math.pi))


def pairs(n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        a = random_pose(rng)
        b = random_pose(rng) if k % 3 else Pose(a.x + rng.uniform(-0.5, 0.5), a.y + rng.uniform(-0.5, 0.5),
                                                 rng.uniform(-math.pi, math.pi))
        out.append((a, b))
    return out


@pytest.mark.parametrize("goal,word,length", [
    (Pose(3, 0, 0), "S+", 3.0),
    (Pose(-2, 0, 0), "S-", 2.0),
    (Pose(1, 1, math.pi / 2), "L+", math.pi / 2),
    (Pose(0, 0, 0), "", 0.0),
])
def test_textbook_cases(goal, word, length):
    p = shortest_path(Pose(0, 0, 0), goal)
    assert p.word == word and p.length == pytest.approx(length, abs=1e-12)


def test_endpoint_length_and_continuity():
    for a, b in pairs(300, seed=1):
        p = shortest_path(a, b)
        e = p.end
        assert math.hypot(e.x - b.x, e.y - b.y) < 1e-9
        assert abs(math.remainder(e.theta - b.theta, 2 * math.pi)) < 1e-9
        assert p.length >= math.hypot(b.x - a.x, b.y - a.y) - 1e-12
        s = np.linspace(0, p.length, 200)
        poses = [p.pose_at(v) for v in s]
        steps = [math.hypot(q.x - r.x, q.y - r.y) for q, r in zip(poses[:-1], poses[1:], strict=True)]
        assert max(steps, default=0.0) <= (s[1] - s[0]) * (1 + 1e-9) + 1e-12  # unit speed: no jumps


def test_reversal_symmetry_and_triangle_inequality():
    rng = np.random.default_rng(2)
    for _ in range(200):
        a, b, c = random_pose(rng), random_pose(rng), random_pose(rng)
        ab, ba = shortest_path(a, b).length, shortest_path(b, a).length
        assert ab == pytest.approx(ba, abs=1e-9)
        assert shortest_path(a, c).length <= ab + shortest_path(b, c).length + 1e-9


def test_agrees_with_ompl_on_thousands_of_pairs():
    from ompl import base as ob

    space = ob.ReedsSheppStateSpace(1.0)
    s1, s2 = space.allocState(), space.allocState()
    worst = 0.0
    for a, b in pairs(3000, seed=3):
        s1.setX(a.x), s1.setY(a.y), s1.setYaw(a.theta)
        s2.setX(b.x), s2.setY(b.y), s2.setYaw(b.theta)
        worst = max(worst, abs(shortest_path(a, b).length - space.distance(s1, s2)))
    assert worst < 1e-9


def test_turning_radius_scales_lengths():
    a, b = Pose(0, 0, 0), Pose(2, 3, 1.0)
    assert shortest_path(a, b, 2.0).length == pytest.approx(2 * shortest_path(
        Pose(0, 0, 0), Pose(1, 1.5, 1.0), 1.0).length, rel=1e-12)


def test_motions_feed_the_monitor():
    p = shortest_path(Pose(0, 0, 0), Pose(-1.0, 2.0, 2.5))
    motions = p.motions()
    assert sum(m.length for m in motions) == pytest.approx(p.length)
    big = Ellipse(np.eye(2), [0.0, 0.0], -400.0)
    v = check_motion(big, Footprint.square(), motions)
    assert v.safe and v.check("motion_continuous").passed
