"""Manoeuvres where no waypoint makes progress (untrusted): a beam search over short motion primitives.

A car cannot turn on the spot; facing a wall in a corridor it needs a multi-point turn, forward and in
reverse, inside the space it knows is free.  The search expands every state by the six primitives
(forward / reverse x left / straight / right, PRIMITIVE_M long), keeps those whose body stays in
known-free cells at every sample (a float test: a guide, the monitor certifies whatever is driven),
keeps the BEAM best states by the navigation map's value (cost-to-go plus revisit penalties, see
:mod:`rawsafe.planning.navigation`) and returns the primitive sequence to the best state found, if it
improves on the start by at least PROGRESS_M.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.footprint import Footprint, Pose
from ..core.known_free import KnownFree
from ..core.motion import ArcMotion, LineMotion, Motion, TurnMotion
from . import compiled
from .navigation import NavigationMap

PRIMITIVE_M = 0.3
DEPTH = 10
BEAM = 40
#: states are valued this far (m) ahead of the pose, so that turning towards the route counts
LOOK_AHEAD_M = 0.7
#: body samples per primitive (the body's outline every half cell at each)
SAMPLES = 6
#: a manoeuvre must lower the map's value by this much (m) to be worth driving
PROGRESS_M = 0.3
#: metres of value charged per metre driven (prefers short manoeuvres) and per gear change
LENGTH_COST = 0.3
REVERSAL_COST = 0.5
_PRIMITIVES = [(gear, steer) for gear in (1, -1) for steer in (0, 1, -1)]
#: a differential-drive base: forward, reverse, and turns on the spot by PRIMITIVE_M rad either way
_SPIN_PRIMITIVES = [(1, 0), (-1, 0), (1, 1), (1, -1)]


def _propagate(poses: np.ndarray, gear: int, steer: int, length: float, radius: float | None) -> np.ndarray:
    """End poses (n, 3) after one primitive from ``poses`` (n, 3): x' = gear cos, y' = gear sin, theta' =
    gear steer / radius (the car's kinematics, closed form); with ``radius`` None, a turn on the spot by
    ``length`` rad (steer +1 counter-clockwise)."""
    x, y, th = poses.T
    if steer != 0 and radius is None:
        return np.stack([x, y, th + steer * length], 1)
    if steer == 0:
        return np.stack([x + gear * length * np.cos(th), y + gear * length * np.sin(th), th], 1)
    dth = gear * steer * length / radius
    cx, cy = x - steer * radius * np.sin(th), y + steer * radius * np.cos(th)
    th2 = th + dth
    return np.stack([cx + steer * radius * np.sin(th2), cy - steer * radius * np.cos(th2), th2], 1)


class ManeuverSearch:
    """Beam search over primitives in the known-free map, valued by the navigation map."""

    def __init__(self, known: KnownFree, nav: NavigationMap, footprint: Footprint, turning_radius: float | None
                 ) -> None:
        """``turning_radius`` None: a differential-drive base (turns on the spot instead of arcs)."""
        self.known, self.nav, self.radius = known, nav, turning_radius
        self.primitives = _SPIN_PRIMITIVES if turning_radius is None else _PRIMITIVES
        v = footprint.vertices
        edges = np.roll(v, -1, axis=0) - v
        per_edge = np.maximum(1, np.ceil(np.hypot(edges[:, 0], edges[:, 1]) / (0.5 * known.cell))).astype(int)
        self.body = np.vstack([v[k] + np.outer(np.arange(n) / n, edges[k]) for k, n in enumerate(per_edge)])

    def _free(self, poses: np.ndarray) -> np.ndarray:
        """Do the body's sample points at ``poses`` (n, 3) all fall in known-free cells?  (floats)"""
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        if compiled.AVAILABLE:
            return compiled.body_in_known(np.ascontiguousarray(poses[:, 0]), np.ascontiguousarray(poses[:, 1]), c, s,
                                           self.body, float(self.known.origin[0]), float(self.known.origin[1]),
                                           self.known.cell, self.known.known)
        bx, by = self.body[:, 0], self.body[:, 1]
        px = poses[:, 0:1] + c[:, None] * bx - s[:, None] * by
        py = poses[:, 1:2] + s[:, None] * bx + c[:, None] * by
        i = np.floor((px - self.known.origin[0]) / self.known.cell).astype(int)
        j = np.floor((py - self.known.origin[1]) / self.known.cell).astype(int)
        shape = self.known.known.shape
        inside = (i >= 0) & (j >= 0) & (i < shape[0]) & (j < shape[1])
        ok = np.zeros(i.shape, dtype=bool)
        ok[inside] = self.known.known[i[inside], j[inside]]
        return ok.all(axis=1)

    def value(self, poses: np.ndarray) -> np.ndarray:
        """The map's value LOOK_AHEAD_M ahead of each pose (n, 3): a pose facing along the route is worth more
        than one facing a wall."""
        ahead = poses[:, :2] + LOOK_AHEAD_M * np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], 1)
        return self.nav.value(ahead)

    def plan(self, pose: Pose) -> list[Motion] | None:
        """Primitives to the best state the search reaches, or None when none improves by PROGRESS_M."""
        beam = np.array([pose.as_tuple()])
        cost, last_gear, history = np.zeros(1), np.zeros(1, dtype=int), [[]]
        start_value = float(self.value(beam)[0])
        best, best_value = None, start_value - PROGRESS_M
        for _ in range(DEPTH):
            ends, costs, gears, hist = [], [], [], []
            samples = [_propagate(beam, gear, steer, PRIMITIVE_M * k / SAMPLES, self.radius)
                       for gear, steer in self.primitives for k in range(1, SAMPLES + 1)]
            free_all = self._free(np.vstack(samples)).reshape(len(self.primitives), SAMPLES, len(beam)).all(axis=1)
            for (gear, steer), free in zip(self.primitives, free_all, strict=True):
                end = _propagate(beam, gear, steer, PRIMITIVE_M, self.radius)
                step = cost + LENGTH_COST * PRIMITIVE_M + REVERSAL_COST * ((last_gear != 0) & (last_gear != gear))
                for i in np.flatnonzero(free):
                    ends.append(end[i])
                    costs.append(step[i])
                    gears.append(gear)
                    hist.append(history[i] + [(gear, steer)])
            if not ends:
                break
            ends_a, costs_a = np.array(ends), np.array(costs)
            values = self.value(ends_a) + costs_a
            keys = np.stack([np.floor(ends_a[:, 0] / 0.2), np.floor(ends_a[:, 1] / 0.2),
                             np.round(ends_a[:, 2] / (math.pi / 12)) % 24], 1)
            order = np.argsort(values)
            order = order[np.isfinite(values[order])]
            _, first = np.unique(keys[order], axis=0, return_index=True)
            keep = order[np.sort(first)][:BEAM]
            if len(keep) and values[keep[0]] < best_value:
                best, best_value = hist[keep[0]], float(values[keep[0]])
            beam, cost = ends_a[keep], costs_a[keep]
            last_gear = np.array(gears)[keep]
            history = [hist[k] for k in keep]
            if not len(beam):
                break
        if best is None:
            return None
        motions: list[Motion] = []
        p = pose
        for gear, steer in best:
            m = LineMotion(p, PRIMITIVE_M, gear) if steer == 0 else TurnMotion(p, PRIMITIVE_M, steer) \
                if self.radius is None else ArcMotion(p, PRIMITIVE_M, gear, steer, self.radius)
            motions.append(m)
            p = m.end
        return motions
