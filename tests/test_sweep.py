"""The swept-region check: its polygons cover the body along the motion, and motion_clear decides exactly."""

import math
from fractions import Fraction

import numpy as np
import pytest

from rawsafe import ArcMotion, Footprint, LineMotion, Pose
from rawsafe.core import sweep
from rawsafe.core.known_free import KnownFree


def _inside_some(polygons, points, tol=1e-9):
    """Mask: points within ``tol`` metres of (or inside) one of the convex polygons."""
    out = np.zeros(len(points), dtype=bool)
    for poly in polygons:
        v = np.array([[float(x), float(y)] for x, y in poly])
        a, b = v, np.roll(v, -1, axis=0)
        e = b - a
        n = np.hypot(e[:, 0], e[:, 1])
        dist = (e[None, :, 0] * (points[:, None, 1] - a[None, :, 1])
                - e[None, :, 1] * (points[:, None, 0] - a[None, :, 0])) / n[None, :]
        out |= (dist >= -tol).all(axis=1)
    return out


@pytest.mark.parametrize("seed", range(4))
def test_polygons_cover_the_body_at_every_sampled_pose(seed):
    rng = np.random.default_rng(seed)
    fp = Footprint.rectangle(1.4, 0.8, 0.3)
    for _ in range(25):
        start = Pose(*rng.uniform(-50, 50, 2), float(rng.uniform(-math.pi, math.pi)))
        if rng.random() < 0.3:
            m = LineMotion(start, float(rng.uniform(0, 3)), int(rng.choice([-1, 1])))
        else:
            m = ArcMotion(start, float(rng.uniform(0, 8)), int(rng.choice([-1, 1])), int(rng.choice([-1, 1])),
                          float(rng.uniform(0.2, 3)))
        polygons = sweep.swept_polygons(fp, m)
        for s in np.linspace(0, m.length, 60):
            body = fp.at(m.pose_at(s))
            # the body's vertices and points on its edges lie in the union of the polygons
            edges = body[:, None, :] + np.linspace(0, 1, 5)[None, :, None] * (np.roll(body, -1, 0) - body)[:, None, :]
            assert _inside_some(polygons, edges.reshape(-1, 2)).all()


def test_the_arc_pieces_are_tight():
    """Pieces of SWEEP_PIECE_RAD bulge by about R phi^2 / 8 beyond the swept region: a few mm."""
    fp = Footprint.square(1.0)
    m = ArcMotion(Pose(0, 0, 0), 1.0, 1, 1, 1.0)
    polygons = sweep.swept_polygons(fp, m)
    radius = max(np.hypot(*(fp.at(m.start) - m.centre).T))
    for poly in polygons:
        far = max(math.hypot(float(x) - m.centre[0], float(y) - m.centre[1]) for x, y in poly)
        assert far <= radius / math.cos(sweep.SWEEP_PIECE_RAD / 2) + 1e-9
    assert len(polygons) == math.ceil(1.0 / sweep.SWEEP_PIECE_RAD)


def test_polygon_square_decisions_are_exact_at_contact():
    h = Fraction(1, 10)
    tri = [(Fraction(0), Fraction(0)), (Fraction(1), Fraction(0)), (Fraction(0), Fraction(1))]
    assert sweep.polygon_meets_square(tri, Fraction(1), Fraction(0), h)            # touches a corner
    assert not sweep.polygon_meets_square(tri, Fraction(1) + Fraction(1, 2**200), Fraction(0), h)
    assert sweep.polygon_meets_square(tri, Fraction(1, 2), Fraction(1, 2), h)      # touches the hypotenuse
    assert not sweep.polygon_meets_square(tri, Fraction(1, 2) + Fraction(1, 2**200), Fraction(1, 2), h)


def _free_map(free_box):
    """A known-free grid whose known cells are those inside ``free_box`` = (x0, y0, x1, y1)."""
    known = KnownFree((-10, -10, 10, 10), 0.1)
    i, j = np.meshgrid(np.arange(known.known.shape[0]), np.arange(known.known.shape[1]), indexing="ij")
    x, y = known.origin[0] + 0.1 * i, known.origin[1] + 0.1 * j
    x0, y0, x1, y1 = free_box
    known.known[:] = (x >= x0 - 1e-9) & (x + 0.1 <= x1 + 1e-9) & (y >= y0 - 1e-9) & (y + 0.1 <= y1 + 1e-9)
    return known


def test_motion_clear_and_its_duration():
    known = _free_map((-1.0, -1.0, 4.0, 1.0))          # a 5 x 2 m free box around the 1 m square body
    fp = Footprint.square(1.0)
    assert known.motion_clear(fp, [LineMotion(Pose(0, 0, 0), 3.0)]).passed        # front edge reaches x = 3.5
    assert not known.motion_clear(fp, [LineMotion(Pose(0, 0, 0), 3.6)]).passed
    assert not known.motion_clear(fp, [LineMotion(Pose(0, 0, 0), 0.6, -1)]).passed  # reversing out of the box
    T, kept, check = known.clear_duration(fp, [LineMotion(Pose(0, 0, 0), 10.0)], t_max=10.0)
    assert check.passed and 3.5 - 1e-3 <= T + 0.5 <= 4.0 + 1e-9
    assert not known.motion_clear(fp, [ArcMotion(Pose(0, 0, 0), 1.5, 1, 1, 1.0)]).passed   # turns into the wall
    assert not known.motion_clear(fp, [LineMotion(Pose(-8, 0, 0), 30.0)]).passed            # off the grid


def test_the_float_points_stay_within_their_error_bound_at_the_domain_extremes():
    """Far from the origin (9 km), large radii and full turns: every exact polygon vertex lies within
    FLOAT_POINT_ERROR_M of one of the float points the filter uses."""
    rng = np.random.default_rng(5)
    fp = Footprint.rectangle(1.4, 0.8, 0.3)
    for _ in range(12):
        start = Pose(*rng.uniform(-9e3, 9e3, 2), float(rng.uniform(-math.pi, math.pi)))
        radius = float(rng.choice([0.01, 1.0, 500.0]))
        m = ArcMotion(start, float(rng.uniform(0.5, 8)) * radius, 1, int(rng.choice([-1, 1])), radius)
        exact_pieces, float_pieces = sweep.swept_polygons(fp, m), sweep.swept_points_float(fp, m)
        assert len(exact_pieces) == len(float_pieces) <= 71
        for poly, pts in zip(exact_pieces, float_pieces, strict=True):
            for x, y in poly:
                assert np.hypot(pts[:, 0] - float(x), pts[:, 1] - float(y)).min() <= sweep.FLOAT_POINT_ERROR_M
