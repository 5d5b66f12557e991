"""2-D worlds of polygon and circle obstacles, the ground-truth collision test of a pose, and world files.

The ground truth judges every experiment: it tests the robot's real body against
the real obstacles, independent of anything the robot sensed or believed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.footprint import Footprint, Pose
from ..core.geometry import convex_contains
from ..core.validate import as_points, as_scalar, as_vector
from ..errors import InvalidArgument
from .index import BoxIndex

#: Polygons of smaller area (m^2) are refused as degenerate.
_DEGENERATE_AREA_M2 = 1e-12


@dataclass(frozen=True)
class Polygon:
    """A simple polygon obstacle (convex or not), vertices in metres, world frame."""

    vertices: np.ndarray

    def __post_init__(self) -> None:
        v = np.array(as_points(self.vertices, "polygon", allow_empty=False))
        if len(v) < 3:
            raise InvalidArgument("polygon", f"needs at least 3 vertices, got {len(v)}")
        area = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
        if abs(area) < _DEGENERATE_AREA_M2:
            raise InvalidArgument("polygon", f"is degenerate (area {area:g} m^2)")
        if area < 0:
            v = v[::-1].copy()
        edges = _edges(v)
        n = len(edges)
        i, j = np.triu_indices(n, 2)                 # pairs of edges that share no vertex
        keep = ~((i == 0) & (j == n - 1))
        i, j = i[keep], j[keep]
        if len(i):
            cross = _segments_intersect(edges, edges)[i, j] if n <= 64 else \
                np.array([_segments_intersect(edges[a][None], edges[b][None])[0, 0] for a, b in zip(i, j, strict=True)])
            if cross.any():
                k = int(np.argmax(cross))
                raise InvalidArgument("polygon", f"edges {i[k]} and {j[k]} cross: the polygon must be simple")
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    def edges(self) -> np.ndarray:
        """(n, 2, 2) array of edges."""
        return _edges(self.vertices)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Even-odd point-in-polygon test for (k, 2) points."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        v, w = self.vertices, np.roll(self.vertices, -1, axis=0)
        x, y = pts[:, 0:1], pts[:, 1:2]
        crosses = ((v[:, 1] > y) != (w[:, 1] > y)) & (
            x < (w[:, 0] - v[:, 0]) * (y - v[:, 1]) / np.where(w[:, 1] == v[:, 1], 1e-300, w[:, 1] - v[:, 1]) + v[:, 0])
        return (crosses.sum(axis=1) % 2) == 1


@dataclass(frozen=True)
class Circle:
    """A disc obstacle: centre (m), radius (m)."""

    centre: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", as_vector(self.centre, "circle.centre", 2))
        object.__setattr__(self, "radius", as_scalar(self.radius, "circle.radius", low=0.0, low_open=True,
                                                     high=1e4))


Obstacle = Polygon | Circle


@dataclass(frozen=True)
class World:
    """Obstacles inside the rectangle ``bounds`` = (xmin, ymin, xmax, ymax); the bounds are walls."""

    bounds: tuple[float, float, float, float]
    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self) -> None:
        b = as_vector(self.bounds, "bounds", 4)
        if not (b[0] < b[2] and b[1] < b[3]):
            raise InvalidArgument("bounds", f"must be (xmin, ymin, xmax, ymax) with min < max, got {b.tolist()}")
        object.__setattr__(self, "bounds", tuple(float(v) for v in b))
        for i, o in enumerate(self.obstacles):
            if not isinstance(o, (Polygon, Circle)):
                raise InvalidArgument(f"obstacles[{i}]", f"must be a Polygon or Circle, got {type(o).__name__}")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "_index", None)

    def _boxes(self) -> tuple[BoxIndex, np.ndarray, np.ndarray]:
        """The obstacles' bounding boxes bucketed (built on first use), and every polygon edge with the starts of
        each obstacle's edges in it (a circle has none)."""
        if self._index is None:
            lo = np.array([o.vertices.min(0) if isinstance(o, Polygon) else o.centre - o.radius
                           for o in self.obstacles]).reshape(-1, 2)
            hi = np.array([o.vertices.max(0) if isinstance(o, Polygon) else o.centre + o.radius
                           for o in self.obstacles]).reshape(-1, 2)
            edges = [o.edges() if isinstance(o, Polygon) else np.zeros((0, 2, 2)) for o in self.obstacles]
            starts = np.cumsum([0] + [len(e) for e in edges])
            object.__setattr__(self, "_index", (BoxIndex(lo, hi), np.concatenate(edges or [np.zeros((0, 2, 2))]),
                                                starts))
        return self._index

    def near(self, lo: np.ndarray, hi: np.ndarray) -> list[int]:
        """Indices of the obstacles whose bounding boxes meet the box [lo, hi] (m): every obstacle that can."""
        return self._boxes()[0].meeting(lo, hi).tolist()

    def wall_segments(self, lo: np.ndarray | None = None, hi: np.ndarray | None = None) -> np.ndarray:
        """Every straight edge (polygons and bounds) as an (n, 2, 2) array; with a box [lo, hi], the bounds'
        edges and those of the polygons near it (:meth:`near`)."""
        x0, y0, x1, y1 = self.bounds
        box = _edges(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
        _, edges, starts = self._boxes()
        if lo is None:
            return np.concatenate([box, edges])
        return np.concatenate([box] + [edges[starts[i]:starts[i + 1]] for i in self.near(lo, hi)])

    def circles(self, lo: np.ndarray | None = None, hi: np.ndarray | None = None) -> list[Circle]:
        """The disc obstacles (with a box [lo, hi]: those near it)."""
        found = self.obstacles if lo is None else [self.obstacles[i] for i in self.near(lo, hi)]
        return [o for o in found if isinstance(o, Circle)]

    def inside_bounds(self, points: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = self.bounds
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)

    def collides(self, footprint: Footprint, pose: Pose) -> bool:
        """Ground truth: does the body at ``pose`` touch an obstacle or leave the bounds?"""
        body = footprint.at(pose)
        if not self.inside_bounds(body).all():
            return True
        body_edges = _edges(body)
        for i in self.near(body.min(0), body.max(0)):  # bounding boxes that miss the body's cannot touch it
            o = self.obstacles[i]
            if isinstance(o, Circle):
                if _polygon_circle_distances(body, o.centre[None])[0] <= o.radius:
                    return True
            elif (_segments_intersect(body_edges, o.edges()).any() or o.contains(body).any()
                    or convex_contains(body, o.vertices).any()):
                return True
        return False

    def point_is_free(self, point: np.ndarray) -> bool:
        p = np.asarray(point, dtype=float).reshape(1, 2)
        if not self.inside_bounds(p)[0]:
            return False
        for o in (self.obstacles[i] for i in self.near(p[0], p[0])):
            if isinstance(o, Circle):
                if math.hypot(*(p[0] - o.centre)) <= o.radius:
                    return False
            elif o.contains(p)[0]:
                return False
        return True


def _edges(v: np.ndarray) -> np.ndarray:
    return np.stack([v, np.roll(v, -1, axis=0)], axis=1)


def _cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _segments_intersect(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(n, m) mask: closed segment A[i] meets closed segment B[j]."""
    p, r = A[:, None, 0, :], (A[:, 1, :] - A[:, 0, :])[:, None, :]
    q, s = B[None, :, 0, :], (B[:, 1, :] - B[:, 0, :])[None, :, :]
    d1 = _cross2(r, q - p)
    d2 = _cross2(r, q + s - p)
    d3 = _cross2(s, p - q)
    d4 = _cross2(s, p + r - q)
    proper = (d1 * d2 <= 0) & (d3 * d4 <= 0)
    collinear = (d1 == 0) & (d2 == 0)
    if collinear.any():  # overlapping projections on the common line
        t0 = np.sum((q - p) * r, axis=-1)
        t1 = np.sum((q + s - p) * r, axis=-1)
        rr = np.sum(r * r, axis=-1)
        overlap = (np.minimum(t0, t1) <= rr) & (np.maximum(t0, t1) >= 0)
        proper = np.where(collinear, overlap, proper)
    return proper


def _polygon_circle_distances(poly: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Distance from each centre to the convex polygon (0 inside it)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    rel = centres[:, None, :] - a[None]
    t = np.clip(np.sum(rel * ab, axis=2) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    d = np.min(np.hypot(*(rel - t[..., None] * ab).transpose(2, 0, 1)), axis=1)
    return np.where(convex_contains(poly, centres), 0.0, d)


def world_from_dict(doc: object, field: str = "world") -> World:
    """{"bounds": [x0, y0, x1, y1], "obstacles": [{"polygon": [[x, y], ...]} | {"circle": [x, y], "radius": r}]}"""
    if not isinstance(doc, dict):
        raise InvalidArgument(field, f"must be an object, got {type(doc).__name__}")
    if "bounds" not in doc:
        raise InvalidArgument(f"{field}.bounds", "is missing")
    obstacles: list[Obstacle] = []
    for i, o in enumerate(doc.get("obstacles", [])):
        f = f"{field}.obstacles[{i}]"
        try:
            if isinstance(o, dict) and "polygon" in o:
                obstacles.append(Polygon(o["polygon"]))
            elif isinstance(o, dict) and "circle" in o:
                obstacles.append(Circle(o["circle"], o.get("radius")))
            else:
                raise InvalidArgument("kind", "must be {'polygon': [...]} or {'circle': [x, y], 'radius': r}")
        except InvalidArgument as exc:
            raise InvalidArgument(f, str(exc)) from None
    try:
        return World(tuple(doc["bounds"]), tuple(obstacles))
    except (InvalidArgument, TypeError) as exc:
        raise InvalidArgument(f"{field}.bounds", str(exc)) from None


def world_to_dict(world: World) -> dict:
    obs = [{"polygon": o.vertices.tolist()} if isinstance(o, Polygon) else
           {"circle": o.centre.tolist(), "radius": o.radius} for o in world.obstacles]
    return {"bounds": list(world.bounds), "obstacles": obs}
