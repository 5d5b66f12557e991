"""Worlds to and from shapely geometries (the ``shapely`` extra).

``world_from_shapely(geometries, bounds)``: every ``Polygon`` (and each part of a ``MultiPolygon`` or
``GeometryCollection``) becomes a rawsafe :class:`~rawsafe.world.Polygon` obstacle.  What a world cannot hold
is reported, never dropped silently: a polygon's holes (the free space inside it is not imported: the
obstacle is taken solid, the cautious reading), and points, lines and empty geometries (no area).

``world_to_shapely(world)``: polygons as they are; a disc as the regular polygon that *contains* it (vertices
at r / cos(pi / n)), so that a planner treating the shapes as obstacles never sees less than the disc.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from .._extras import require
from ..errors import InvalidArgument
from .model import Circle, Obstacle, Polygon, World

#: vertices of the polygon that stands for a disc in world_to_shapely
DISC_SIDES = 64


def world_from_shapely(geometries: Iterable, bounds: tuple[float, float, float, float] | None = None,
                       margin: float = 1.0) -> tuple[World, list[str]]:
    """A world of the polygons among ``geometries`` (metres); ``bounds`` default to their extent grown by
    ``margin``.  Returns (world, what was not imported, with why)."""
    require("shapely")
    from shapely.geometry.base import BaseGeometry

    obstacles: list[Obstacle] = []
    skipped: list[str] = []

    def add(g, where: str) -> None:
        if not isinstance(g, BaseGeometry):
            raise InvalidArgument(where, f"must be a shapely geometry, got {type(g).__name__}")
        kind = g.geom_type
        if g.is_empty:
            skipped.append(f"{where}: empty {kind}")
        elif kind == "Polygon":
            obstacles.append(Polygon(np.asarray(g.exterior.coords)[:-1, :2]))
            if len(g.interiors):
                skipped.append(f"{where}: {len(g.interiors)} hole(s) taken as solid (the space inside is not imported)")
        elif kind in ("MultiPolygon", "GeometryCollection"):
            for k, part in enumerate(g.geoms):
                add(part, f"{where}.geoms[{k}]")
        else:
            skipped.append(f"{where}: a {kind} has no area (buffer it to make an obstacle)")

    for i, g in enumerate(geometries):
        add(g, f"geometries[{i}]")
    if bounds is None:
        if not obstacles:
            raise InvalidArgument("geometries", "hold no polygon; give the bounds")
        pts = np.vstack([o.vertices for o in obstacles])
        lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
        bounds = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    return World(tuple(bounds), tuple(obstacles)), skipped


def world_to_shapely(world: World) -> list:
    """The world's obstacles as shapely polygons (a disc: the regular DISC_SIDES-gon containing it)."""
    require("shapely")
    from shapely.geometry import Polygon as ShapelyPolygon

    out = []
    for o in world.obstacles:
        if isinstance(o, Circle):
            a = (np.arange(DISC_SIDES) + 0.5) * 2 * math.pi / DISC_SIDES
            r = o.radius / math.cos(math.pi / DISC_SIDES)
            out.append(ShapelyPolygon(o.centre + r * np.stack([np.cos(a), np.sin(a)], axis=1)))
        else:
            out.append(ShapelyPolygon(o.vertices))
    return out
