"""Reusable hypothesis strategies: ellipses, points, convex footprints, motions, local scenes.

Constructive (no filtering with ``assume``): SPD matrices as L L^T + I, convex
footprints as points on an ellipse at increasing angles; everything shrinks
towards small, round numbers.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from rawsafe import ArcMotion, Ellipse, Footprint, LineMotion, Pose

coord = st.floats(-6.0, 6.0, allow_nan=False, allow_infinity=False)
small = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


@st.composite
def ellipses(draw, *, min_eig: float = 0.0) -> Ellipse:
    """f = (x - c)^T P (x - c) - R^2 with P = L L^T + (1 + min_eig) I - I ... i.e. P >= I when min_eig >= 0."""
    l11 = draw(st.floats(0.0, 2.0))
    l21 = draw(small)
    l22 = draw(st.floats(0.0, 2.0))
    L = np.array([[l11, 0.0], [l21, l22]])
    P = L @ L.T + (1.0 + min_eig) * np.eye(2)
    P[1, 0] = P[0, 1]
    c = np.array([draw(small), draw(small)])
    R2 = draw(st.floats(0.5, 40.0))
    q = -2.0 * P @ c
    r = float(c @ P @ c - R2)
    return Ellipse(P, q, r)


def points(max_size: int = 30):
    return st.lists(st.tuples(coord, coord), min_size=0, max_size=max_size, unique=True).map(
        lambda v: np.array(v, dtype=float).reshape(-1, 2))


@st.composite
def footprints(draw) -> Footprint:
    """A strictly convex polygon around the origin: 3–8 vertices on an ellipse, increasing angles."""
    n = draw(st.integers(3, 8))
    base = np.sort(np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n, unique=True))))
    angles = 2 * math.pi * (np.arange(n) + 0.8 * base) / n
    a, b = draw(st.floats(0.3, 1.2)), draw(st.floats(0.3, 1.2))
    return Footprint(np.stack([a * np.cos(angles), b * np.sin(angles)], axis=1))


poses = st.builds(Pose, st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-math.pi, math.pi))


def motions():
    line = st.builds(LineMotion, poses, st.floats(0.0, 3.0), st.sampled_from([1, -1]))
    arc = st.builds(ArcMotion, poses, st.floats(0.0, 7.0), st.sampled_from([1, -1]), st.sampled_from([1, -1]),
                    st.floats(0.5, 3.0))
    return st.one_of(line, arc)
