"""The four experiment worlds of paper §V and their start–goal pairs, built from a seed.

The paper's figures are not available, so the worlds follow its descriptions:

* ``convex``: 7 convex obstacles in a 40 x 40 m world, 15 pairs;
* ``arbitrary``: 7 non-convex obstacles (stars, L, U and T shapes), 40 x 40 m, 15 pairs;
* ``corridors``: a 50 x 50 m grid of blocks and corridors, six of them closed into dead ends
  (a structured world like Fig. 6), 50 pairs;
* ``circles``: 48 discs in a 105 x 105 m world, 50 pairs.

A start or goal is accepted only when the body's circumscribed disc clears every
obstacle by ``PAIR_CLEARANCE_M`` (so the start is feasible, paper Theorem 1) and the
two are at least ``min_separation`` apart; the start heading points at the goal
(the paper does not state its start headings).  ``write_suite`` stores a world and
its pairs as a suite file (JSON, ``examples/paper_<name>.json``) that
``rawsafe run FILE --pair K`` replays.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.footprint import Footprint, Pose
from ..errors import InvalidArgument
from ..io.scenario import Suite
from ..world.clearance import obstacle_distance
from ..world.model import Circle, Polygon, World
from .visibility import hull

SUITES = ("convex", "arbitrary", "corridors", "circles")
#: Clearance (m) beyond the body's circumscribed disc that every start and goal keeps from the obstacles.
PAIR_CLEARANCE_M = 0.5
#: RRT iterations per run (paper §V: 10^4; 2.5 * 10^4 in corridors and circles).
RRT_ITERATIONS = {"convex": 10_000, "arbitrary": 10_000, "corridors": 25_000, "circles": 25_000}


def build_suite(name: str, seed: int = 0) -> Suite:
    """The world ``name`` (one of ``SUITES``) with its pairs, reproducible from ``seed``."""
    if name not in SUITES:
        raise InvalidArgument("suite", f"must be one of {SUITES}, got {name!r}")
    rng = np.random.default_rng([seed, SUITES.index(name)])
    make, count, separation = _RECIPES[name]
    world = make(rng)
    return Suite(name, world, _pairs(world, rng, count, separation), RRT_ITERATIONS[name], seed)


def _pairs(world: World, rng: np.random.Generator, count: int, separation: float) -> tuple:
    need = Footprint.square(1.0).circumradius + PAIR_CLEARANCE_M
    x0, y0, x1, y1 = world.bounds
    out = []
    while len(out) < count:
        cand = rng.uniform([x0, y0], [x1, y1], size=(2, 2))
        if obstacle_distance(world, cand).min() <= need or math.dist(*cand) < separation:
            continue
        heading = math.atan2(*(cand[1] - cand[0])[::-1])
        out.append((Pose(cand[0][0], cand[0][1], heading), cand[1]))
    return tuple(out)


def _place(rng: np.random.Generator, shapes, bounds, gap: float, tries: int = 20_000) -> list[np.ndarray]:
    """Translate each (centred) shape to a random spot keeping ``gap`` m between bounding discs and walls."""
    placed: list[tuple[np.ndarray, float]] = []
    out = []
    x0, y0, x1, y1 = bounds
    for shape in shapes:
        rad = float(np.max(np.hypot(*shape.T)))
        for _ in range(tries):
            c = rng.uniform([x0 + rad + gap, y0 + rad + gap], [x1 - rad - gap, y1 - rad - gap])
            if all(math.dist(c, d) >= rad + r + gap for d, r in placed):
                placed.append((c, rad))
                out.append(shape + c)
                break
        else:
            raise RuntimeError("could not place every obstacle; lower the gap")
    return out


def _convex_world(rng: np.random.Generator) -> World:
    shapes = []
    for _ in range(7):
        pts = rng.uniform(-1, 1, size=(8, 2)) * rng.uniform(2.0, 4.5, size=2)
        shape = hull(pts)
        shapes.append(shape - shape.mean(0))
    return World((0, 0, 40, 40), tuple(Polygon(s) for s in _place(rng, shapes, (0, 0, 40, 40), 2.0)))


def _arbitrary_world(rng: np.random.Generator) -> World:
    def star(k):
        a = 2 * np.pi * (np.arange(k) + rng.uniform(0.1, 0.9, k)) / k  # star-shaped about 0: simple
        r = rng.uniform(1.0, 3.5, k)
        return np.stack([r * np.cos(a), r * np.sin(a)], 1)

    def rotate(v):  # quarter turns keep the collinear edges of L, U, T exactly collinear
        return v @ np.linalg.matrix_power(np.array([[0.0, 1.0], [-1.0, 0.0]]), int(rng.integers(4)))

    ell = np.array([[0, 0], [6, 0], [6, 1.2], [1.2, 1.2], [1.2, 5], [0, 5]], float) - [2, 2]
    you = np.array([[0, 0], [6, 0], [6, 5], [4.8, 5], [4.8, 1.2], [1.2, 1.2], [1.2, 5], [0, 5]], float) - [3, 2]
    tee = np.array([[0, 4], [2.4, 4], [2.4, 0], [3.6, 0], [3.6, 4], [6, 4], [6, 5.2], [0, 5.2]], float) - [3, 2.6]
    shapes = [rotate(s) for s in (star(9), star(11), star(8), ell, ell, you, tee)]
    return World((0, 0, 40, 40), tuple(Polygon(s) for s in _place(rng, shapes, (0, 0, 40, 40), 2.0)))


def _rect(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    return Polygon([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def _corridor_world(rng: np.random.Generator) -> World:
    """A 4 x 4 grid of blocks between 4.5 m corridors; walls close six corridor segments into dead ends."""
    width, block = 4.5, (50.0 - 5 * 4.5) / 4
    lo = [width + k * (block + width) for k in range(4)]
    blocks = [_rect(x, y, x + block, y + block) for x in lo for y in lo]
    # a wall across the corridor between two neighbouring blocks, at one end of the segment
    segments = [(i, j, axis) for i in range(3) for j in range(4) for axis in (0, 1)]
    walls = []
    for i, j, axis in (segments[k] for k in rng.choice(len(segments), size=6, replace=False)):
        a, b = lo[i] + block, lo[i + 1]          # the corridor between block columns (or rows) i and i + 1
        c = lo[j] + (block - 1.0 if rng.random() < 0.5 else 0.0)  # wall at one end of the segment
        walls.append(_rect(a, c, b, c + 1.0) if axis == 0 else _rect(c, a, c + 1.0, b))
    return World((0, 0, 50, 50), tuple(blocks + walls))


def _circle_world(rng: np.random.Generator) -> World:
    radii = rng.uniform(1.5, 4.0, 48)
    placed: list[tuple[np.ndarray, float]] = []
    for r in radii:
        for _ in range(20_000):
            c = rng.uniform(r + 2.0, 105 - r - 2.0, 2)
            if all(math.dist(c, d) >= r + s + 3.0 for d, s in placed):
                placed.append((c, float(r)))
                break
        else:
            raise RuntimeError("could not place 48 discs")
    return World((0, 0, 105, 105), tuple(Circle(c, r) for c, r in placed))


#: world builder, number of pairs, minimum start–goal distance (m)
_RECIPES = {"convex": (_convex_world, 15, 20.0), "arbitrary": (_arbitrary_world, 15, 20.0),
            "corridors": (_corridor_world, 50, 15.0), "circles": (_circle_world, 50, 40.0)}
