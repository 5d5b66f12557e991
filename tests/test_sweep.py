"""The swept-region check: its polygons cover the body along the motion, and motion_clear decides exactly."""

import math
from fractions import Fraction

import numpy as np
import pytest

from rawsafe import ArcMotion, Disc, Footprint, LineMotion, Pose, TurnMotion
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


def _random_motion(rng):
    start = Pose(*rng.uniform(-20, 20, 2), float(rng.uniform(-math.pi, math.pi)))
    if rng.random() < 0.3:
        return LineMotion(start, float(rng.uniform(0, 3)), int(rng.choice([-1, 1])))
    return ArcMotion(start, float(rng.uniform(0, 6)), int(rng.choice([-1, 1])), int(rng.choice([-1, 1])),
                     float(rng.uniform(0.2, 3)))


@pytest.mark.parametrize("seed", range(2))
def test_the_float_filters_agree_with_the_exact_test_where_they_decide(seed):
    """Squares around and across random sweeps: "clearly meets" only where the exact polygon meets, "clearly
    apart" only where it does not, and between them they decide most squares."""
    rng = np.random.default_rng(seed)
    fp = Footprint.rectangle(1.4, 0.8, 0.3)
    decided = total = met = 0
    for _ in range(10):
        m = _random_motion(rng)
        for poly, pts in zip(sweep.swept_polygons(fp, m), sweep.swept_points_float(fp, m), strict=True):
            h = float(rng.choice([0.05, 0.1, 0.5]))
            lower_left = pts[rng.integers(len(pts), size=30)] + rng.uniform(-1.5 * h, 0.5 * h, (30, 2))
            meet, apart = sweep.clearly_meet(pts, lower_left, h), sweep.clearly_apart(pts, lower_left, h)
            for (x0, y0), mt, ap in zip(lower_left, meet, apart, strict=True):
                truth = sweep.polygon_meets_square(poly, Fraction(float(x0)), Fraction(float(y0)), Fraction(h))
                assert not (mt and not truth) and not (ap and truth)
                total, decided, met = total + 1, decided + bool(mt or ap), met + bool(mt)
    assert decided >= 0.95 * total and met >= 0.3 * total


def test_clearly_meet_keeps_its_margin():
    """A point, or a square's corner, less than SEPARATION_M inside is left to the exact test; touching is not
    "clearly" meeting."""
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    h, eps = 0.1, 0.5 * sweep.SEPARATION_M
    assert sweep.clearly_meet(tri, np.array([[-0.05, -0.05]]), h)[0]               # a vertex well inside
    assert not sweep.clearly_meet(tri, np.array([[-h + eps, -0.05]]), h)[0]       # the vertex eps from its edge
    assert sweep.clearly_meet(tri, np.array([[0.2, 0.2]]), h)[0]                   # the square inside the triangle
    assert not sweep.clearly_meet(tri, np.array([[0.5 - eps, 0.5 - eps]]), h)[0]  # its corner eps from an edge
    assert not sweep.clearly_meet(tri, np.array([[1.0, 0.0]]), h)[0]               # touching at a vertex
    poly = [(Fraction(x), Fraction(y)) for x, y in tri.tolist()]
    assert sweep.polygon_meets_square(poly, Fraction(1), Fraction(0), Fraction(h))   # the exact test decides that


def test_motion_clear_decides_as_the_exact_test_alone(monkeypatch):
    """The float "meets" filter changes no decision: clear_duration on random maps and motions gives the same
    prefixes and checks with the filter and with every undecided cell sent to the exact test."""
    rng = np.random.default_rng(11)
    fp = Footprint.rectangle(1.0, 0.6, 0.2)
    cases = []
    for _ in range(12):
        known = KnownFree((-10, -10, 10, 10), 0.1)
        known.known[1:-1, 1:-1] = rng.random((known.known.shape[0] - 2, known.known.shape[1] - 2)) < 0.97
        known.known[80:120, 80:120] = True
        m = ArcMotion(Pose(0, 0, float(rng.uniform(-3, 3))), 4.0, 1, int(rng.choice([-1, 1])), 1.5) \
            if rng.random() < 0.6 else LineMotion(Pose(0, 0, float(rng.uniform(-3, 3))), 4.0)
        cases.append((known, m))
    filtered = [known.clear_duration(fp, [m], 4.0) for known, m in cases]
    monkeypatch.setattr(sweep, "clearly_meet", lambda pts, lower_left, h, radius=0.0: np.zeros(len(lower_left), bool))
    alone = [known.clear_duration(fp, [m], 4.0) for known, m in cases]
    assert [(t, c.passed, c.margin, c.detail) for t, _, c in filtered] == \
        [(t, c.passed, c.margin, c.detail) for t, _, c in alone]
    assert any(t < 4.0 for t, _, _ in filtered) and any(t > 0.5 for t, _, _ in filtered)


def test_a_turn_on_the_spot_is_covered_and_decided_like_an_arc_about_the_reference_point(monkeypatch):
    """The region a body sweeps turning about its reference point lies in the polygons (every sampled pose,
    angles up to several turns), the float points stay within their bound of the exact ones, and with the
    tangent points dropped (a mutant that covers only the chords) a turn's sweep misses the body."""
    from rawsafe.core.motion import TurnMotion

    rng = np.random.default_rng(5)
    fp = Footprint.rectangle(1.4, 0.8, 0.3)                     # the reference point is off the body's centre
    for _ in range(40):
        start = Pose(*rng.uniform(-50, 50, 2), float(rng.uniform(-math.pi, math.pi)))
        m = TurnMotion(start, float(rng.choice([rng.uniform(0, 1), rng.uniform(1, 7), 2 * math.pi])),
                       int(rng.choice([-1, 1])))
        polygons = sweep.swept_polygons(fp, m)
        for s in np.linspace(0, m.angle, 80):
            assert _inside_some(polygons, fp.at(m.pose_at(s))).all(), (m, s)
        for exact_pts, float_pts in zip(polygons, sweep.swept_points_float(fp, m), strict=True):
            ex = np.array([[float(x), float(y)] for x, y in exact_pts])
            assert all(np.min(np.hypot(*(float_pts - p).T)) <= sweep.FLOAT_POINT_ERROR_M for p in ex)
    m = TurnMotion(Pose(0.0, 0.0, 0.0), 1.0, 1)
    monkeypatch.setattr(sweep, "tangent_point", lambda c, a, b, cos: a)
    mutant = sweep.swept_polygons(fp, m)
    assert not all(_inside_some(mutant, fp.at(m.pose_at(s)), tol=1e-12).all() for s in np.linspace(0, 1.0, 200))


def test_motion_clear_knows_turns_on_the_spot():
    from rawsafe.core.motion import TurnMotion

    known = KnownFree((-5, -5, 5, 5), 0.1)
    known.add_disc(np.array([0.0, 0.0]), 0.9)
    fp = Footprint.rectangle(1.0, 0.4, 0.5)                     # circumradius 0.539 m: any turn stays in the disc
    assert known.motion_clear(fp, [TurnMotion(Pose(0, 0, 0), 2 * math.pi, 1)]).passed
    long_body = Footprint.rectangle(2.0, 0.4, 1.0)              # circumradius 1.02 m: a quarter turn leaves it
    assert not known.motion_clear(long_body, [TurnMotion(Pose(0, 0, 0), math.pi / 2, 1)]).passed
    assert known.motion_clear(long_body, [TurnMotion(Pose(0, 0, 0), 0.0, 1)]).passed is False   # the body alone
    T, kept, check = known.clear_duration(fp, [TurnMotion(Pose(0, 0, 0), 1.0, -1), LineMotion(Pose(0, 0, -1.0), 2.0)],
                                          t_max=3.0)
    assert check.passed and 1.0 < T < 1.5 and kept[0].angle == 1.0


# ---------------------------------------------------------------------------------------------- a true disc
def _grown_distance(polygon, points):
    """Distance (floats) from each point to the convex polygon (one or two points too); 0 inside."""
    from shapely.geometry import MultiPoint, Point

    hull = MultiPoint([(float(x), float(y)) for x, y in polygon]).convex_hull
    return np.array([hull.distance(Point(*p)) for p in points])


def _random_disc_motion(rng, start):
    kind = rng.integers(3)
    if kind == 0:
        return LineMotion(start, float(rng.uniform(0, 3)), int(rng.choice([-1, 1])))
    if kind == 1:
        return ArcMotion(start, float(rng.uniform(0, 8)), int(rng.choice([-1, 1])), int(rng.choice([-1, 1])),
                         float(rng.uniform(0.3, 3)))
    return TurnMotion(start, float(rng.uniform(0, 7)), int(rng.choice([-1, 1])))


def test_a_disc_sweeps_within_its_centres_polygons_grown_by_its_radius():
    """Every sampled point of the disc, along random lines, arcs and turns, lies within the radius of one of
    the centre's polygons (checked with shapely, independently); a turn on the spot sweeps one point."""
    rng = np.random.default_rng(3)
    ring = np.stack([np.cos(np.linspace(0, 2 * np.pi, 24)), np.sin(np.linspace(0, 2 * np.pi, 24))], 1)
    for _ in range(60):
        body = Disc(float(rng.uniform(0.05, 1.0)))
        m = _random_disc_motion(rng, Pose(*rng.uniform(-50, 50, 2), float(rng.uniform(-3, 3))))
        polygons = sweep.swept_polygons(body, m)
        for s in np.linspace(0, m.length, 40):
            p = m.pose_at(s)
            points = p.position + body.radius * ring
            d = np.min([_grown_distance(poly, points) for poly in polygons], axis=0)
            assert (d <= body.radius + 1e-9).all(), (m, s)
        if isinstance(m, TurnMotion):
            assert all(len(poly) == 1 for poly in polygons)


def test_the_grown_square_test_is_the_exact_distance():
    """polygon_meets_square with a radius against shapely's distance on random polygons (1 to 5 points) and
    squares, away from ties; and at contact exactly: a disc touching a square's corner or edge meets it."""
    from shapely.geometry import MultiPoint, box

    rng = np.random.default_rng(8)
    decided = 0
    for _ in range(600):
        pts = [(Fraction(float(x)), Fraction(float(y))) for x, y in rng.uniform(-2, 2, (rng.integers(1, 6), 2))]
        poly = sweep.convex_hull(pts) if len(pts) > 2 else sorted(set(pts))
        x0, y0, h, r = (float(v) for v in (*rng.uniform(-3, 3, 2), rng.uniform(0.05, 1), rng.uniform(0, 1.5)))
        d = MultiPoint([(float(x), float(y)) for x, y in poly]).convex_hull.distance(box(x0, y0, x0 + h, y0 + h))
        if abs(d - r) < 1e-9:
            continue
        decided += 1
        assert sweep.polygon_meets_square(poly, Fraction(x0), Fraction(y0), Fraction(h), Fraction(r)) == (d <= r)
    assert decided > 550
    one = [(Fraction(0), Fraction(0))]
    assert sweep.polygon_meets_square(one, Fraction(3), Fraction(4), Fraction(1), Fraction(5))      # corner at 5
    below = Fraction(1, 10**30)
    assert not sweep.polygon_meets_square(one, Fraction(3), Fraction(4), Fraction(1), Fraction(5) - below)
    edge = [(Fraction(-1), Fraction(0)), (Fraction(1), Fraction(0))]   # a corner (0.5, 2) faces the edge's middle
    assert sweep.polygon_meets_square(edge, Fraction(1, 2), Fraction(2), Fraction(1), Fraction(2))
    assert not sweep.polygon_meets_square(edge, Fraction(1, 2), Fraction(2), Fraction(1), Fraction(2) - below)


def test_a_disc_turns_on_the_spot_where_its_containing_polygon_cannot():
    """Rotation invariance: a disc of 0.5 m turns freely in a known disc of 0.505 m, where the 16-gon that
    contains it (circumradius 0.51 m) cannot even stand; it drives, decided as a disc, up to the corridor's end."""
    known = KnownFree((-5, -5, 5, 5), 0.01)
    known.add_disc(np.array([0.0, 0.0]), 0.5 + 0.005 + math.sqrt(2) * 0.01)
    body = Disc(0.5)
    assert known.motion_clear(body, [TurnMotion(Pose(0, 0, 0.3), 2 * math.pi, 1)]).passed
    assert not known.motion_clear(Footprint.circle(0.5), [LineMotion(Pose(0, 0, 0.3), 0.0)]).passed
    known.add_polygon(np.array([[0.0, -0.6], [4.0, -0.6], [4.0, 0.6], [0.0, 0.6]]))     # a corridor to x = 4
    T, _, check = known.clear_duration(body, [LineMotion(Pose(0, 0, 0.0), 5.0)], 5.0)
    assert check.passed and 4.0 - 0.5 - 0.02 <= T <= 4.0 - 0.5, T


def test_the_disc_filters_change_no_decision(monkeypatch):
    """The float filters with a radius decide as the exact test alone: clear_duration of discs on random maps
    gives the same prefixes and checks with both filters and with every cell sent to the exact test."""
    rng = np.random.default_rng(12)
    cases = []
    for _ in range(10):
        known = KnownFree((-10, -10, 10, 10), 0.1)
        known.known[1:-1, 1:-1] = rng.random((known.known.shape[0] - 2, known.known.shape[1] - 2)) < 0.97
        known.known[80:120, 80:120] = True
        m = _random_disc_motion(rng, Pose(0, 0, rng.uniform(-3, 3)))
        cases.append((known, Disc(float(rng.uniform(0.1, 0.6))), m))
    filtered = [known.clear_duration(body, [m], m.length) for known, body, m in cases]
    monkeypatch.setattr(sweep, "clearly_meet", lambda pts, lower_left, h, radius=0.0: np.zeros(len(lower_left), bool))
    monkeypatch.setattr(sweep, "clearly_apart", lambda pts, lower_left, h, radius=0.0: np.zeros(len(lower_left), bool))
    alone = [known.clear_duration(body, [m], m.length) for known, body, m in cases]
    assert [(t, c.passed, c.detail) for t, _, c in filtered] == [(t, c.passed, c.detail) for t, _, c in alone]
    assert any(t < m.length for (t, _, _), (_, _, m) in zip(filtered, cases, strict=True))
    assert any(t > 0.5 for t, _, _ in filtered)


@pytest.mark.parametrize("mutant", ["no corner-to-edge distances", "the radius left out of the box",
                                    "touching counted as apart"])
def test_each_part_of_the_disc_test_is_needed(monkeypatch, mutant):
    """Mutation test: with any one part of the disc decision removed, a motion whose disc touches an unknown
    cell is certified -- each part is what makes the check sound.  The disc of 0.25 m drives from (-1, 0) to
    (1, 0); the unknown cell [0, 0.125] x [0.25, 0.375] lies exactly 0.25 m above the path's middle (all
    exact doubles), far from both ends."""
    known = KnownFree((-5, -5, 5, 5), 0.125)
    known.known[1:-1, 1:-1] = True
    known.known[40, 42] = False
    body, m = Disc(0.25), LineMotion(Pose(-1.0, 0.0, 0.0), 2.0)
    monkeypatch.setattr(sweep, "clearly_meet", lambda pts, lower_left, h, radius=0.0: np.zeros(len(lower_left), bool))
    check = known.motion_clear(body, [m])
    assert not check.passed and "[0.0, 0.25]" in check.detail
    if mutant == "no corner-to-edge distances":
        def vertices_only(polygon, x0, y0, h):
            return min(max(x0 - x, 0, x - x0 - h) ** 2 + max(y0 - y, 0, y - y0 - h) ** 2 for x, y in polygon)
        monkeypatch.setattr(sweep, "squared_distance_to_square", vertices_only)
    elif mutant == "the radius left out of the box":
        monkeypatch.setattr(Disc, "core_radius", property(lambda self: 0.0))
    else:
        original = sweep.squared_distance_to_square
        monkeypatch.setattr(sweep, "squared_distance_to_square",
                            lambda polygon, x0, y0, h: original(polygon, x0, y0, h) * (1 + Fraction(1, 10**40)))
    assert known.motion_clear(body, [m]).passed
