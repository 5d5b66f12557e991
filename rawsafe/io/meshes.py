"""What of a 3-D collision geometry lies in the robot's plane: heights, and meshes cut into polygons.

A Gazebo world is 3-D; rawsafe's worlds are the plane the lidar scans.  :class:`Heights` states that plane: the
sensor's height S (the lidar's, above the floor z = 0), the ground clearance C below which geometry is floor
(the robot drives over it) and the robot's height T above which it is ceiling (the robot drives under it),
0 <= C < S <= T.  A geometry spanning z0..z1 (posed in the world) is then

* **below**: z1 <= C -- the floor, a slab, a ramp under it: not an obstacle (dropped, counted);
* **above**: z0 >= T -- a ceiling, a lamp: not an obstacle (dropped, counted);
* **unseen**: in the robot's height band [C, T] but not at S -- the body can meet it and the lidar cannot see
  it: not in the plane, so the certificate must assume it absent (refused in sound mode unless allowed);
* **cut** at S into polygons, the obstacle; if it reaches wider anywhere in [C, T] than at S (a sofa's base under
  the lidar, a ball wider above its cut) the obstacle is its widest outline over the band (the cuts at S and at
  BAND_CUTS heights across [C, T], united) and that the lidar sees less of it than the body can meet is stated.

Meshes (STL, OBJ, COLLADA ``.dae``) are read with trimesh (the ``meshes`` extra: trimesh, pycollada, shapely),
COLLADA's ``<unit meter>`` applied as Gazebo applies it (its ``up_axis`` is ignored, as Gazebo ignores it), the SDF
``<scale>`` and pose applied in 3-D, and the triangles crossing each height cut into segments that shapely nodes
and polygonizes; lines that close no polygon (an open surface, a wall modelled as one sheet) are kept as lines.
The outline then enters the world as the cells of a grid of side ``min_width`` (the sensor assumption's width,
aligned to the world's origin) that it meets, merged into rectangles: a superset of the outline by less than a
cell's diagonal, whose pieces are each at least ``min_width`` wide with right angles -- the sensor assumption S
holds for them by construction, however a furniture mesh's cut is shaped (its own slivers would break S).
Units: metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InvalidArgument

#: heights across the robot's band [C, T] at which a mesh is also cut, to find how wide it reaches
BAND_CUTS = 6
#: areas (m^2) below this are rounding: a band outline this much larger than the cut at the sensor's height
#: counts as wider, parts this large narrower than the sensor assumption's width count as narrow
AREA_TOLERANCE_M2 = 1e-4
#: heights this close (m) to C or T count as at it
HEIGHT_TOLERANCE_M = 1e-9
#: segment end points are rounded to this (m) so that the cuts of neighbouring triangles meet
SNAP_M = 1e-6


@dataclass(frozen=True)
class Heights:
    """The plane a 3-D world is cut at (module docstring): ``sensor`` S (m above the floor; the lidar's
    height), ``clearance`` C (geometry wholly below is floor: the default 5 cm takes a floor slab or a mat for
    the floor, as a costmap's minimum obstacle height does; a robot that cannot cross a 5 cm sill states less)
    and ``robot`` T (wholly above is ceiling; default S: a lidar on top of the robot).  Comparisons allow
    HEIGHT_TOLERANCE_M (a slab's top computed as z + size / 2)."""

    sensor: float = 0.2
    clearance: float = 0.05
    robot: float | None = None

    def __post_init__(self) -> None:
        for name in ("sensor", "clearance") + (("robot",) if self.robot is not None else ()):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0):
                raise InvalidArgument(f"heights.{name}", f"must be a finite height >= 0 m, got {v!r}")
        if self.robot is None:
            object.__setattr__(self, "robot", float(self.sensor))
        if not self.clearance < self.sensor:
            raise InvalidArgument("heights.clearance", f"must be below the sensor's height {self.sensor:g} m, got "
                                                       f"{self.clearance:g} m (rawsafe run --ground-clearance)")
        if not self.sensor <= self.robot:
            raise InvalidArgument("heights.robot", f"must be at least the sensor's height {self.sensor:g} m, got "
                                                   f"{self.robot:g} m (rawsafe run --robot-height)")

    def describe(self) -> str:
        return (f"cut at the sensor's height {self.sensor:g} m; floor below {self.clearance:g} m, ceiling above the "
                f"robot's {self.robot:g} m")

    def classify(self, z0: float, z1: float) -> str | None:
        """Why a geometry spanning z0..z1 is not cut at S ("below", "above", "unseen"), or None."""
        if z1 <= self.clearance + HEIGHT_TOLERANCE_M:
            return "below"
        if z0 >= self.robot - HEIGHT_TOLERANCE_M:
            return "above"
        if not z0 <= self.sensor <= z1:
            return "unseen"
        return None

    def why(self, kind: str) -> str:
        return {"below": f"below the ground clearance {self.clearance:g} m (floor)",
                "above": f"above the robot's height {self.robot:g} m (ceiling)",
                "unseen": f"within the robot's heights {self.clearance:g}-{self.robot:g} m but not at the sensor's "
                          f"{self.sensor:g} m, so the lidar cannot see it (rawsafe run --slice-height, "
                          "--robot-height)"}[kind]


@dataclass(frozen=True)
class Cut:
    """The outline of one geometry in the plane: ``polygons`` ((k, 2) vertex arrays, world frame, or
    :class:`~rawsafe.world.Circle` discs), or ``kind`` "below" / "above" / "unseen" and no polygons; ``wider``:
    the band outline exceeds the cut at S (m^2 by which); ``open``: the cut at S had lines that close no
    polygon; ``narrow``: the area (m^2) of its parts narrower than the sensor assumption's width (what a
    ``min_width`` opening of the outline removes), imported as cells that wide."""

    polygons: tuple[np.ndarray, ...] = ()
    kind: str | None = None
    wider: float = 0.0
    open: bool = False
    narrow: float = 0.0


class MeshReader:
    """Meshes read once each (a model placed twice is read once), in metres."""

    def __init__(self) -> None:
        self._meshes: dict[Path, object] = {}

    def read(self, path: Path):
        """The mesh at ``path`` (trimesh.Trimesh, metres), or InvalidArgument naming the file and why not."""
        if path not in self._meshes:
            self._meshes[path] = _read_mesh(path)
        return self._meshes[path]


def _read_mesh(path: Path):
    import importlib.util

    needs = ("trimesh", "shapely") + (("collada",) if path.suffix.lower() == ".dae" else ())
    absent = [m for m in needs if importlib.util.find_spec(m) is None]
    if absent:
        raise InvalidArgument(str(path), f"is a mesh: reading it needs {', '.join(absent)} (python3 -m pip install "
                                         "\"rawsafe[meshes]\")")
    import trimesh

    if not path.is_file():
        raise InvalidArgument(str(path), "does not exist")
    if path.suffix.lower() not in (".stl", ".obj", ".dae"):
        raise InvalidArgument(str(path), f"is a {path.suffix or 'suffix-less'} mesh: STL, OBJ and COLLADA (.dae) "
                                         "are read")
    try:
        loaded = trimesh.load(str(path))
        units = getattr(loaded, "units", None)
        mesh = loaded.to_geometry() if isinstance(loaded, trimesh.Scene) else loaded    # the scene graph applied
        if units not in (None, "meters", "m"):
            mesh.apply_scale(trimesh.units.unit_conversion(units, "meters"))
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
    except Exception as exc:   # noqa: BLE001 -- any reader failure: name the file and the reader's words
        raise InvalidArgument(str(path), f"cannot be read as a mesh ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InvalidArgument(str(path), "holds no triangles")
    return mesh


def cut_mesh(mesh, transform: np.ndarray, heights: Heights, min_width: float) -> Cut:
    """The outline (module docstring) of ``mesh`` (metres) under the 4 x 4 ``transform`` (scale and pose), as the
    rectangles of the ``min_width`` grid cells it meets."""
    import trimesh

    vertices = np.asarray(mesh.vertices) @ transform[:3, :3].T + transform[:3, 3]
    triangles = vertices[np.asarray(mesh.faces)]
    z0, z1 = float(vertices[:, 2].min()), float(vertices[:, 2].max())
    kind = heights.classify(z0, z1)
    if kind is not None:
        return Cut(kind=kind)
    parts = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=len(mesh.faces))
    at_sensor, opened = _outline(triangles, parts, heights.sensor)
    band = [max(heights.clearance, z0), min(heights.robot, z1)]
    widest = at_sensor
    for h in np.linspace(band[0], band[1], BAND_CUTS):
        if h != heights.sensor:
            widest = widest.union(_outline(triangles, parts, float(h))[0])
    wider = float(widest.difference(at_sensor).area)
    if wider <= AREA_TOLERANCE_M2:
        return replace(cells_of(at_sensor, min_width), open=opened)
    return replace(cells_of(widest, min_width), wider=wider, open=opened)


def narrower_than(region, width: float) -> float:
    """The area (m^2) of the region's parts narrower than ``width`` (m): what an opening by a ``width`` square
    (shrink by width / 2, grow back, mitred corners) removes; 0 below AREA_TOLERANCE_M2."""
    d = width / 2 * (1 - 1e-3)                 # a part exactly width wide (a 5 cm table leg) passes
    opened = region.buffer(-d, join_style="mitre").buffer(d, join_style="mitre")
    lost = float(region.difference(opened).area)
    return lost if lost > AREA_TOLERANCE_M2 else 0.0


def cells_of(region, width: float) -> Cut:
    """A region (shapely) as the cells of side ``width`` it meets, with the area of its parts narrower than
    ``width``."""
    return Cut(tuple(_grid_rectangles(region, width)), narrow=narrower_than(region, width))


def _outline(triangles: np.ndarray, parts: np.ndarray, h: float):
    """The region (shapely) the triangles enclose at height h, with the lines that close none; and whether there
    were such lines.  Each connected part of the mesh encloses the faces of its cut's arrangement that a ray
    from them crosses its cut an odd number of times (a ring-shaped wall encloses the ring, not the arena
    inside it); the parts' regions are united (overlapping solids stay solid)."""
    from shapely import MultiLineString, polygonize, unary_union

    z = triangles[:, :, 2] - h
    crossing = (z > 0).any(axis=1) & ~(z > 0).all(axis=1)
    regions, opened = [], False
    for part in np.unique(parts[crossing]):
        segments = _segments(triangles[crossing & (parts == part)], h)
        if not len(segments):
            continue
        lines = unary_union(MultiLineString([s for s in segments]))       # noded: crossings become vertices
        faces = list(polygonize(getattr(lines, "geoms", [lines])).geoms)
        inside = unary_union([f for f in faces if _odd(f.representative_point(), segments)])
        covered = unary_union(faces)
        loose = lines.difference(covered.buffer(SNAP_M)) if not covered.is_empty else lines   # lines no face holds
        if not loose.is_empty and loose.length >= 10 * SNAP_M:
            regions.append(loose)
            opened = True
        regions.append(inside)
    return (unary_union(regions) if regions else MultiLineString()), opened


def _odd(point, segments: np.ndarray) -> bool:
    """Whether the ray from ``point`` towards +x crosses an odd number of the (n, 2, 2) segments."""
    (a, b) = segments[:, 0], segments[:, 1]
    px, py = point.x, point.y
    spans = (a[:, 1] > py) != (b[:, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(spans & (x > px)) % 2)


def _segments(triangles: np.ndarray, h: float) -> np.ndarray:
    """The (n, 2, 2) segments in which the plane z = h cuts the triangles (n, 3, 3), end points snapped."""
    z = triangles[:, :, 2] - h
    above = z > 0
    crossing = above.any(axis=1) & ~above.all(axis=1)
    t, z = triangles[crossing], z[crossing]
    out = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        cut = (z[:, a] > 0) != (z[:, b] > 0)
        w = np.where(cut, z[:, a] / np.where(cut, z[:, a] - z[:, b], 1.0), np.nan)
        out.append(t[:, a, :2] + w[:, None] * (t[:, b, :2] - t[:, a, :2]))
    points = np.stack(out, axis=1)                                 # (m, 3 edges, 2); two edges cut
    ends = np.sort(np.where(np.isnan(points[..., 0]), 3, np.arange(3)), axis=1)[:, :2]
    seg = np.round(np.take_along_axis(points, ends[..., None], axis=1) / SNAP_M) * SNAP_M
    return seg[np.any(seg[:, 0] != seg[:, 1], axis=1)]


def _grid_rectangles(region, cell: float) -> list[np.ndarray]:
    """The cells of side ``cell`` (aligned to the origin) that the region or its lines meet, as rectangles (runs
    of cells along each row, merged with the same run of the rows after)."""
    import shapely

    from ._cells import rectangles

    if region.is_empty:
        return []
    x0, y0, x1, y1 = region.bounds
    i0, j0 = math.floor(x0 / cell), math.floor(y0 / cell)
    nx, ny = math.floor(x1 / cell) - i0 + 1, math.floor(y1 / cell) - j0 + 1
    shapely.prepare(region)
    xs, ys = (i0 + np.arange(nx)) * cell, (j0 + np.arange(ny)) * cell
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    boxes = shapely.box(gx.ravel(), gy.ravel(), gx.ravel() + cell, gy.ravel() + cell)
    blocked = shapely.intersects(region, boxes).reshape(nx, ny)
    out = []
    for a, b, c, d in rectangles(blocked):          # rows a..b-1 are x cells, columns c..d-1 y cells
        xa, xb, yc, yd = xs[a], xs[0] + b * cell, ys[c], ys[0] + d * cell
        out.append(np.array([[xa, yc], [xb, yc], [xb, yd], [xa, yd]]))
    return out
