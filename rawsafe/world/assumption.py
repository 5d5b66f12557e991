"""Does a known world meet the sound mode's sensor assumption S(alpha, w)?

S(alpha, w) (``rawsafe.core.known_free``) asks for obstacles that are unions of convex pieces, each with
interior angles >= alpha and at least w wide (a disc: 2 r >= w).  A convex polygon is its own piece.
A non-convex polygon is cut into convex pieces (an ear-clipping triangulation that clips the fattest ear
first, then Hertel-Mehlhorn: drop every diagonal whose two sides merge into a convex piece) and each
piece is checked; a polygon whose pieces fail is reported even though another decomposition might pass,
since S is then not shown.  The width of a convex piece is its smallest extent across any edge direction
(the largest distance of a vertex from the edge's line, minimised over edges).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.known_free import SensorAssumption
from .model import Circle, Polygon, World

ANGLE_TOLERANCE_RAD = 1e-9    # an interior angle this close to alpha passes
#: a width this close (relative) below min_width passes: a grid map's cells are k x resolution wide, and their
#: float corner coordinates (origin + j resolution) make that 1e-15 m short of it
WIDTH_TOLERANCE = 1e-9
CONVEX_TOLERANCE = 1e-12      # |cross| below this (m^2) is a straight vertex


@dataclass(frozen=True)
class AssumptionViolation:
    """Obstacle ``index`` of the world breaks S: ``reason`` says how (angle in degrees, width in metres);
    ``width``: the narrow piece's width (m), when too narrow is what breaks it."""

    index: int
    reason: str
    width: float | None = None

    def __str__(self) -> str:
        return f"obstacles[{self.index}] {self.reason}"


def sensor_assumption_violations(world: World, assumption: SensorAssumption) -> list[AssumptionViolation]:
    """Every obstacle of ``world`` that S(alpha, w) does not hold for (empty: S holds, shown piece by piece)."""
    alpha, w = assumption.min_corner_angle, assumption.min_width
    out = []
    # a grid map's cells: right angles (S allows them when alpha <= 90 deg), the shorter side the width
    boxes = _axis_aligned_boxes(world) if alpha <= math.pi / 2 + ANGLE_TOLERANCE_RAD else {}
    for i, obstacle in enumerate(world.obstacles):
        if i in boxes:
            width = boxes[i]
            if width < w * (1 - WIDTH_TOLERANCE):
                out.append(AssumptionViolation(i, f"is {width:.3g} m wide, narrower than min_width = {w:g} m", width))
            continue
        if isinstance(obstacle, Circle):
            if 2 * obstacle.radius < w:
                out.append(AssumptionViolation(i, f"is a disc {2 * obstacle.radius:.3g} m wide, narrower than "
                                                  f"min_width = {w:g} m", 2 * obstacle.radius))
            continue
        assert isinstance(obstacle, Polygon)
        for k, piece in enumerate(convex_pieces(obstacle.vertices)):
            where = "" if _is_convex(obstacle.vertices) else f" (convex piece {k})"
            angle = float(interior_angles(piece).min())
            if angle < alpha - ANGLE_TOLERANCE_RAD:
                out.append(AssumptionViolation(i, f"has an interior angle of {math.degrees(angle):.3g} deg{where}, "
                                                  f"below min_corner_angle = {math.degrees(alpha):.3g} deg"))
                break
            width = convex_width(piece)
            if width < w * (1 - WIDTH_TOLERANCE):
                out.append(AssumptionViolation(i, f"is {width:.3g} m wide{where}, narrower than min_width = {w:g} m",
                                               width))
                break
    return out


def _axis_aligned_boxes(world: World) -> dict[int, float]:
    """{index: width} of the obstacles that are axis-aligned rectangles (4 vertices, each edge along x or y; the
    width the shorter side), found for all at once."""
    quads = [(i, o.vertices) for i, o in enumerate(world.obstacles) if isinstance(o, Polygon) and len(o.vertices) == 4]
    if not quads:
        return {}
    v = np.array([q for _, q in quads])
    e = np.roll(v, -1, axis=1) - v
    aligned = np.all((e[..., 0] == 0) != (e[..., 1] == 0), axis=1) & np.all(
        (e[:, 0] == 0) != (e[:, 1] == 0), axis=1)      # each edge along an axis, consecutive edges across
    width = np.minimum(np.abs(e[:, :2]).sum(axis=2)[:, 0], np.abs(e[:, :2]).sum(axis=2)[:, 1])
    return {quads[k][0]: float(width[k]) for k in np.flatnonzero(aligned)}


def interior_angles(v: np.ndarray) -> np.ndarray:
    """Interior angles (rad) of a counter-clockwise polygon at each vertex (> pi at reflex vertices)."""
    a = v - np.roll(v, 1, axis=0)
    b = np.roll(v, -1, axis=0) - v
    turn = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1))
    return math.pi - turn


def convex_width(v: np.ndarray) -> float:
    """Smallest width (m) of a convex polygon: min over edges of the farthest vertex from the edge's line."""
    e = np.roll(v, -1, axis=0) - v
    n = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.hypot(e[:, 0], e[:, 1])[:, None]
    return float(np.abs((v[None, :, :] - v[:, None, :]) @ n[:, :, None]).squeeze(-1).max(axis=1).min())


def convex_pieces(vertices: np.ndarray) -> list[np.ndarray]:
    """Convex pieces (counter-clockwise vertex arrays) whose union is the simple polygon ``vertices``."""
    v = _drop_straight(np.asarray(vertices, dtype=float))
    if _is_convex(v):
        return [v]
    triangles = _triangulate(v)
    pieces = [list(t) for t in triangles]          # vertex indices into v
    merged = True
    while merged:                                  # Hertel-Mehlhorn: merge across a diagonal while convex
        merged = False
        for a in range(len(pieces)):
            for b in range(a + 1, len(pieces)):
                union = _merge(pieces[a], pieces[b])
                if union is not None and _is_convex(v[union]):
                    pieces[a] = union
                    del pieces[b]
                    merged = True
                    break
            if merged:
                break
    return [v[p] for p in pieces]


def _drop_straight(v: np.ndarray) -> np.ndarray:
    a, b = v - np.roll(v, 1, axis=0), np.roll(v, -1, axis=0) - v
    keep = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) > CONVEX_TOLERANCE
    return v[keep]


def _is_convex(v: np.ndarray) -> bool:
    a, b = v - np.roll(v, 1, axis=0), np.roll(v, -1, axis=0) - v
    return bool((a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] >= -CONVEX_TOLERANCE).all())


def _triangulate(v: np.ndarray) -> list[tuple[int, int, int]]:
    """Ear clipping of a counter-clockwise simple polygon, the ear with the largest smallest angle first."""
    idx = list(range(len(v)))
    out = []
    while len(idx) > 3:
        best, best_angle = None, -1.0
        for k in range(len(idx)):
            i, j, n = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if not _is_ear(v, idx, i, j, n):
                continue
            angle = float(interior_angles(v[[i, j, n]]).min())
            if angle > best_angle:
                best, best_angle = k, angle
        if best is None:     # rounding on a nearly degenerate polygon: clip the first convex vertex
            best = next(k for k in range(len(idx)) if _cross(v[idx[k - 1]], v[idx[k]], v[idx[(k + 1) % len(idx)]]) > 0)
        out.append((idx[best - 1], idx[best], idx[(best + 1) % len(idx)]))
        del idx[best]
    out.append(tuple(idx))
    return out


def _cross(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _is_ear(v: np.ndarray, idx: list[int], i: int, j: int, n: int) -> bool:
    """Vertex j (between i and n) is convex and no other remaining vertex lies in the triangle i j n."""
    if _cross(v[i], v[j], v[n]) <= CONVEX_TOLERANCE:
        return False
    for m in idx:
        if m in (i, j, n):
            continue
        p = v[m]
        if _cross(v[i], v[j], p) >= 0 and _cross(v[j], v[n], p) >= 0 and _cross(v[n], v[i], p) >= 0:
            return False
    return True


def _merge(a: list[int], b: list[int]) -> list[int] | None:
    """The piece a + b across their shared edge (a diagonal), both counter-clockwise, or None."""
    for s in range(len(a)):
        p, q = a[s], a[(s + 1) % len(a)]
        for t in range(len(b)):
            if b[t] == q and b[(t + 1) % len(b)] == p:
                # walk a from q round to p, then b from p round to q (skipping the shared ends)
                ring = [a[(s + 1 + k) % len(a)] for k in range(len(a))]             # q ... p
                rest = [b[(t + 2 + k) % len(b)] for k in range(len(b) - 2)]          # after p ... before q
                return ring + rest
    return None
