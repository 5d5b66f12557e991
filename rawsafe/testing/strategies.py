"""Hypothesis strategies: random worlds, scenarios, footprints, sensor parameters and local scenes.

For property-based tests of rawsafe and of other planners that use its monitor::

    from hypothesis import given
    from rawsafe.testing.strategies import scenarios

    @given(scenarios())
    def test_my_planner(sc):
        ...  # sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc)

Design:

* **Readable shrinking.**  Every length is drawn in whole decimetres and every angle in
  whole degrees, obstacles come as a list of groups, so a failing world shrinks towards few
  groups with round coordinates near the start-to-goal line.
* **Valid by construction.**  Obstacle groups that would touch the start's free disc
  (``start_clearance``, the sound mode's feasible start) or cover the goal are dropped, not
  filtered with ``assume``; only the start-goal distance is rejection-sampled.
* **Within the sensor assumption** S(20 deg, 5 cm) of :mod:`rawsafe.known_free`: every
  obstacle is a union of convex pieces with interior angles >= 20 deg (regular-ish polygons,
  boxes, discs) at least 10 cm wide, and :func:`sensor_params` keeps the gap between
  adjacent rays at the FOV radius below 5 cm.  The paper-faithful mode assumes nothing of the
  kind; the sound mode's guarantee needs it.

Also monitor-level inputs (:func:`ellipses`, :func:`points`, ``poses``, :func:`motions`) and
footprints (:func:`car_footprints`, :func:`convex_footprints`, :func:`footprints`).

Group kinds (``KINDS``): convex polygons, non-convex (L/T/U unions of boxes), circles, dense
and sparse point clusters (discs of 5-10 cm radius, gaps below or above the body width),
corridors with a dead end, narrow passages (a gap 1.1-2 m wide in a wall).
"""

from __future__ import annotations

import math

import numpy as np

try:
    from hypothesis import assume
    from hypothesis import strategies as st
except ImportError:
    from .._extras import require

    require("campaigns")   # raises MissingExtra naming the extra
    raise

from ..core.ellipse import Ellipse
from ..core.footprint import Footprint, Pose
from ..core.motion import ArcMotion, LineMotion
from ..filter import LocalScene
from ..io.scenario import Scenario
from ..io.scene_file import scene_from_dict
from ..world.clearance import obstacle_distance
from ..world.model import Circle, Polygon, World

KINDS = ("convex", "nonconvex", "circles", "dense_cluster", "sparse_cluster", "corridor", "narrow_passage")


def decimetres(low: float, high: float) -> st.SearchStrategy[float]:
    """Lengths in [low, high] metres, in whole decimetres (shrinks towards ``low``)."""
    return st.integers(round(low * 10), round(high * 10)).map(lambda v: v / 10)


degrees = st.integers(0, 359)


def _rot(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _box(centre: np.ndarray, length: float, width: float, deg: float) -> Polygon:
    half = np.array([[-length, -width], [length, -width], [length, width], [-length, width]]) / 2
    return Polygon(half @ _rot(deg).T + centre)


@st.composite
def convex_polygons(draw, centre: np.ndarray) -> tuple[Polygon, ...]:
    """A polygon of 3-8 vertices on a circle (radius 0.3-2 m); arcs weighted 1-3, so every interior
    angle is at least 180 - 6/7 * 180 > 25 deg."""
    n = draw(st.integers(3, 8))
    weights = np.array(draw(st.lists(st.integers(1, 3), min_size=n, max_size=n)), dtype=float)
    angles = math.radians(draw(degrees)) + 2 * math.pi * np.concatenate([[0], np.cumsum(weights)[:-1]]) / weights.sum()
    radius = draw(decimetres(0.3, 2.0))
    return (Polygon(centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)),)


@st.composite
def nonconvex_obstacles(draw, centre: np.ndarray) -> tuple[Polygon, ...]:
    """An L, T or U made of overlapping boxes (arms 1-4 m long, 0.2-1 m thick)."""
    shape = draw(st.sampled_from(["L", "T", "U"]))
    arm, thick, deg = draw(decimetres(1.0, 4.0)), draw(decimetres(0.2, 1.0)), draw(degrees)
    R = _rot(deg)
    base = _box(centre, arm, thick, deg)
    ends = {"L": [arm / 2], "T": [0.0], "U": [-arm / 2, arm / 2]}[shape]
    legs = [_box(centre + R @ np.array([x, (arm - thick) / 2]), thick, arm, deg) for x in ends]
    return (base, *legs)


@st.composite
def circles(draw, centre: np.ndarray) -> tuple[Circle, ...]:
    return (Circle(centre, draw(decimetres(0.2, 1.5))),)


@st.composite
def point_clusters(draw, centre: np.ndarray, dense: bool) -> tuple[Circle, ...]:
    """3-12 small discs (radius 5-10 cm) on a jittered line or ring: dense = gaps 0.1-0.4 m (the body
    cannot pass), sparse = gaps 0.6-1.5 m."""
    k = draw(st.integers(3, 12))
    gap = draw(decimetres(0.1, 0.4) if dense else decimetres(0.6, 1.5))
    radius = draw(st.sampled_from([0.05, 0.1]))
    ring = draw(st.booleans())
    deg = draw(degrees)
    step = gap + 2 * radius
    if ring:
        rad = max(step * k / (2 * math.pi), 0.5)
        a = np.arange(k) * step / rad
        pts = rad * np.stack([np.cos(a), np.sin(a)], axis=1)
    else:
        pts = np.stack([np.arange(k) * step, np.zeros(k)], axis=1)
    pts = pts @ _rot(deg).T + centre
    return tuple(Circle(p, radius) for p in pts)


@st.composite
def corridors(draw, centre: np.ndarray) -> tuple[Polygon, ...]:
    """Two parallel walls 3-8 m long, 1.4-3 m apart, 0.2 m thick, closed at one end (a dead end) or open."""
    length, width, deg = draw(decimetres(3.0, 8.0)), draw(decimetres(1.4, 3.0)), draw(degrees)
    R = _rot(deg)
    walls = [_box(centre + R @ np.array([0.0, s * (width + 0.2) / 2]), length, 0.2, deg) for s in (-1, 1)]
    if draw(st.booleans()):
        walls.append(_box(centre + R @ np.array([(length - 0.2) / 2, 0.0]), 0.2, width + 0.4, deg))
    return tuple(walls)


@st.composite
def narrow_passages(draw, centre: np.ndarray) -> tuple[Polygon, ...]:
    """A wall 0.2-0.5 m thick with a gap 1.1-2 m wide at ``centre`` (two boxes 1-5 m long)."""
    gap, thick, deg = draw(decimetres(1.1, 2.0)), draw(decimetres(0.2, 0.5)), draw(degrees)
    R = _rot(deg)
    out = []
    for s in (-1, 1):
        arm = draw(decimetres(1.0, 5.0))
        out.append(_box(centre + R @ np.array([s * (gap + arm) / 2, 0.0]), arm, thick, deg))
    return tuple(out)


_GROUPS = {"convex": convex_polygons, "nonconvex": nonconvex_obstacles, "circles": circles,
           "dense_cluster": lambda c: point_clusters(c, True), "sparse_cluster": lambda c: point_clusters(c, False),
           "corridor": corridors, "narrow_passage": narrow_passages}


@st.composite
def obstacle_groups(draw, start: np.ndarray, goal: np.ndarray, bounds: tuple[float, float, float, float],
                    kinds: tuple[str, ...] = KINDS) -> tuple:
    """One group of a kind in ``kinds``, anchored near the start-to-goal segment (in the way) or anywhere."""
    if draw(st.booleans()):
        t, off = draw(st.integers(2, 9)) / 10, draw(decimetres(-3.0, 3.0))
        d = goal - start
        normal = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
        centre = np.clip(start + t * d + off * normal, bounds[:2], bounds[2:])
    else:
        centre = np.array([draw(decimetres(bounds[0], bounds[2])), draw(decimetres(bounds[1], bounds[3]))])
    return draw(_GROUPS[draw(st.sampled_from(kinds))](centre))


@st.composite
def worlds_with_start_goal(draw, *, kinds: tuple[str, ...] = KINDS, max_groups: int = 8, start_clearance: float = 1.5,
                           min_goal_distance: float = 4.0, max_goal_distance: float = 14.0
                           ) -> tuple[World, Pose, np.ndarray]:
    """(world, start pose, goal): bounds 12-24 m square-ish, start at least ``start_clearance`` from
    every obstacle, goal in free space ``min_goal_distance``-``max_goal_distance`` m away."""
    W, H = draw(decimetres(12.0, 24.0)), draw(decimetres(12.0, 24.0))
    bounds = (0.0, 0.0, W, H)
    margin = start_clearance + 0.5
    start = np.array([draw(decimetres(margin, W - margin)), draw(decimetres(margin, H - margin))])
    goal = np.array([draw(decimetres(1.0, W - 1.0)), draw(decimetres(1.0, H - 1.0))])
    assume(min_goal_distance <= float(np.hypot(*(goal - start))) <= max_goal_distance)
    heading = draw(st.integers(-180, 179))
    groups = draw(st.lists(obstacle_groups(start, goal, bounds, kinds), min_size=1, max_size=max_groups))
    kept = []
    for g in groups:
        trial = World(bounds, tuple(g))
        if obstacle_distance(trial, start[None])[0] >= start_clearance and trial.point_is_free(goal):
            kept.extend(g)
    world = World(bounds, tuple(kept))
    return world, Pose(float(start[0]), float(start[1]), math.radians(heading)), goal


@st.composite
def car_footprints(draw) -> Footprint:
    """A car-like rectangle 0.6-1.4 m long, 0.4-1.0 m wide, the rear axle 0.1-0.3 m ahead of the rear."""
    length, width = draw(decimetres(0.6, 1.4)), draw(decimetres(0.4, 1.0))
    return Footprint.rectangle(length, width, draw(decimetres(0.1, 0.3)))


@st.composite
def convex_footprints(draw) -> Footprint:
    """A strictly convex polygon around the origin: 3-8 vertices on an ellipse (semi-axes 0.3-1.2 m)."""
    n = draw(st.integers(3, 8))
    base = np.sort(np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n, unique=True))))
    angles = 2 * math.pi * (np.arange(n) + 0.8 * base) / n
    a, b = draw(st.floats(0.3, 1.2)), draw(st.floats(0.3, 1.2))
    return Footprint(np.stack([a * np.cos(angles), b * np.sin(angles)], axis=1))


def footprints() -> st.SearchStrategy[Footprint]:
    """Car-like rectangles or convex polygons about the reference point."""
    return st.one_of(car_footprints(), convex_footprints())


@st.composite
def sensor_params(draw, min_width: float = 0.05) -> dict:
    """Scenario parameters of the FOV and the range sensor: radius 3-8 m, half-angle 30-180 deg, grid
    step 0.2-0.5 m / 1-3 deg, angular resolution at most what keeps the ray gap at the FOV radius
    below ``min_width`` (2 R sin(dphi / 2) <= w)."""
    radius = draw(st.integers(3, 8))
    finest = 2 * math.degrees(math.asin(min_width / (2 * radius)))
    steps = int(finest // 0.05)  # resolution in multiples of 0.05 deg, from 0.1 deg up to the finest allowed
    half_angle = draw(st.sampled_from([30, 45, 60, 75, 90, 120, 180]))
    return {"fov_radius": float(radius), "fov_half_angle_deg": float(half_angle),
            "dr": draw(st.sampled_from([0.2, 0.25, 0.5])), "dtheta_deg": float(draw(st.integers(1, 3))),
            "sensor_resolution_deg": round(0.05 * draw(st.integers(2, max(2, steps))), 2)}


@st.composite
def scenarios(draw, *, mode: str = "sound", max_steps: int = 30, kinds: tuple[str, ...] = KINDS,
              max_groups: int = 8, random_footprint: bool = False, random_sensor: bool = False,
              start_clearance: float = 1.5) -> Scenario:
    """A replayable :class:`~rawsafe.scenario.Scenario` (``to_dict()`` is a scenario file); the start's
    free disc is at least the body's circumradius + 5 cm."""
    params: dict = {"mode": mode, "max_steps": max_steps}
    fp = Footprint.square(1.0)
    if random_footprint:
        fp = draw(car_footprints())
        params["footprint"] = fp.vertices.tolist()
    clearance = max(start_clearance, round(fp.circumradius + 0.05, 2))
    params["initial_free_radius"] = clearance
    world, start, goal = draw(worlds_with_start_goal(kinds=kinds, max_groups=max_groups, start_clearance=clearance))
    if random_sensor:
        params.update(draw(sensor_params()))
    return Scenario("hypothesis scenario", world, start, goal, params)


@st.composite
def scene_documents(draw, max_points: int = 300) -> dict:
    """A scene file (``rawsafe filter FILE``, robot frame): a footprint, an FOV, a goal, and obstacle
    points outside the body -- clusters, collinear runs, points hugging the body, or none."""
    fp = draw(st.one_of(st.just(Footprint.square(1.0)), car_footprints()))
    sp = draw(sensor_params())
    fov = {"radius": sp["fov_radius"], "dr": sp["dr"], "half_angle_deg": sp["fov_half_angle_deg"],
           "dtheta_deg": sp["dtheta_deg"]}
    goal = [draw(decimetres(-30.0, 30.0)), draw(decimetres(-30.0, 30.0))]
    parts = []
    for kind in draw(st.lists(st.sampled_from(["cluster", "line", "hug"]), max_size=4)):
        k = draw(st.integers(1, max(1, max_points // 4)))
        rng = np.random.default_rng(draw(st.integers(0, 2**16)))
        if kind == "cluster":
            c = np.array([draw(decimetres(-6.0, 6.0)), draw(decimetres(-6.0, 6.0))])
            parts.append(c + rng.normal(0.0, draw(decimetres(0.1, 1.5)), (k, 2)))
        elif kind == "line":
            a = np.array([draw(decimetres(-6.0, 6.0)), draw(decimetres(-6.0, 6.0))])
            b = np.array([draw(decimetres(-3.0, 3.0)), draw(decimetres(-3.0, 3.0))])
            parts.append(a + np.linspace(0.0, 1.0, k)[:, None] * b)
        else:  # hugging the body: just outside a random edge
            v = fp.vertices
            i = int(rng.integers(len(v)))
            e0, e1 = v[i], v[(i + 1) % len(v)]
            normal = np.array([e1[1] - e0[1], e0[0] - e1[0]])
            normal /= np.hypot(*normal)
            parts.append(e0 + rng.uniform(0.0, 1.0, (k, 1)) * (e1 - e0) + normal * draw(decimetres(0.1, 0.5)))
    pts = np.unique(np.round(np.vstack(parts), 3), axis=0) if parts else np.zeros((0, 2))
    pts = pts[~fp.contains(pts) & (np.hypot(pts[:, 0], pts[:, 1]) <= fov["radius"] + 1.0)]
    return {"footprint": fp.vertices.tolist(), "obstacles": pts.tolist(), "goal": goal, "fov": fov}


@st.composite
def degenerate_documents(draw) -> dict:
    """A scene file of one degenerate family (``rawsafe.experiments.scenes.degenerate_scene``: 1-3 points,
    near a grid point, collinear, at the grid's edge, far outside, hugging one side, repeated points)."""
    from .degenerate import DEGENERATE_FAMILIES, degenerate_scene

    family = draw(st.sampled_from(DEGENERATE_FAMILIES))
    scene = degenerate_scene(np.random.default_rng(draw(st.integers(0, 2**32 - 1))), family)
    return {"footprint": scene.footprint.vertices.tolist(), "obstacles": scene.obstacles.tolist(),
            "goal": scene.goal.tolist(), "description": f"degenerate scene: {family}"}


def local_scenes(max_points: int = 300) -> st.SearchStrategy[LocalScene]:
    """The :class:`~rawsafe.sdp.LocalScene` of :func:`scene_documents`."""
    return scene_documents(max_points).map(lambda doc: scene_from_dict(doc)[0])


# --- monitor-level inputs: ellipses, point sets, poses and motion segments -------------------------

_coord = st.floats(-6.0, 6.0, allow_nan=False, allow_infinity=False)
_small = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


@st.composite
def ellipses(draw, *, min_eig: float = 0.0) -> Ellipse:
    """f = (x - c)^T P (x - c) - R^2 with P = L L^T + (1 + min_eig) I: P >= I when min_eig >= 0, and
    ``min_eig < 0`` also draws ellipses the monitor must reject."""
    L = np.array([[draw(st.floats(0.0, 2.0)), 0.0], [draw(_small), draw(st.floats(0.0, 2.0))]])
    P = L @ L.T + (1.0 + min_eig) * np.eye(2)
    P[1, 0] = P[0, 1]
    c = np.array([draw(_small), draw(_small)])
    R2 = draw(st.floats(0.5, 40.0))
    return Ellipse(P, -2.0 * P @ c, float(c @ P @ c - R2))


def points(max_size: int = 30) -> st.SearchStrategy[np.ndarray]:
    """Up to ``max_size`` distinct points in [-6, 6]^2 m, shape (n, 2)."""
    return st.lists(st.tuples(_coord, _coord), min_size=0, max_size=max_size, unique=True).map(
        lambda v: np.array(v, dtype=float).reshape(-1, 2))


poses = st.builds(Pose, st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-math.pi, math.pi))


def motions() -> st.SearchStrategy[LineMotion | ArcMotion]:
    """Line (0-3 m) and arc (0-7 m, turning radius 0.5-3 m) segments, either gear."""
    line = st.builds(LineMotion, poses, st.floats(0.0, 3.0), st.sampled_from([1, -1]))
    arc = st.builds(ArcMotion, poses, st.floats(0.0, 7.0), st.sampled_from([1, -1]), st.sampled_from([1, -1]),
                    st.floats(0.5, 3.0))
    return st.one_of(line, arc)
