"""Claim 9 (conditional): the footprint at C_{t+1} lies in Gamma_t^{t+1} = Psi_t ∩ Psi_{t+1} (Lemma 3).

Proven part: if every vertex of Xi(C_{t+1}) has f_t <= 0 and f_{t+1} <= 0 (monitor checks d and f),
the whole convex footprint lies in both ellipses (claim 6 for each quadric), hence in Gamma.

Assumed, not proven — the paper's Lemma 3 needs them and its FOV assumption does not give them:
  H1 Sensing covers the ellipse: every obstacle point inside Psi_t was in O_t.  The paper assumes
     obstacles in the FOV are fully characterised, but Psi_t reaches outside the FOV (its centre
     often lies behind the robot); unseen obstacles there are not excluded by the SDP.  The check
     exhibits such an ellipse on the embedded default scene, so H1 is a real extra assumption.
  H2 The SDP at t+1 is feasible (Psi_{t+1} exists); the paper derives it from H1.
  H3 The executed motion passed the monitor's motion check (Lemmas 1–2).
"""

from __future__ import annotations

import math

import numpy as np

from . import vertex_sufficiency
from ._core import Claim, require


def _ellipse_reaches_unseen_space() -> None:
    from rawsafe.filter import safety_filter
    from rawsafe.io import default_scene_path, load_scene

    scene, fov = load_scene(default_scene_path())
    e = safety_filter(scene).ellipse
    pts = e.boundary(-1.0, 720)
    ang = np.arctan2(pts[:, 1], pts[:, 0])
    rad = np.hypot(pts[:, 0], pts[:, 1])
    outside_fov = (np.abs(ang) > fov.half_angle) | (rad > fov.radius)
    outside_body = ~scene.footprint.contains(pts)
    require(bool(np.any(outside_fov & outside_body)),
            "every point of the ellipse was sensed: H1 would follow from the paper's FOV assumption")
    require(math.isfinite(e.metric_gap()), "ellipse has a metric gap")


def check() -> None:
    vertex_sufficiency.check()
    _ellipse_reaches_unseen_space()


CLAIM = Claim(
    name="overlap",
    statement="If the vertices of Xi(C_{t+1}) are in both ellipses, the whole body is in Gamma_t^{t+1} "
              "(Lemma 3) - conditional on H1-H3, and H1 is not implied by the paper's FOV assumption.",
    symbols="f_t(v_k) <= 0 and f_{t+1}(v_k) <= 0 for all k  =>  conv{v_k} ⊂ Gamma_t^{t+1}",
    check=check,
    assumptions=("claim 6",),
    conditional_on=("H1: every obstacle inside Psi_t was sensed", "H2: the SDP at t+1 is feasible",
                    "H3: the executed motion passed the motion check"),
)
