"""Degenerate scenes, where a certified ellipse obviously exists: the structured back-end answers them itself."""

from pathlib import Path

import numpy as np

from rawsafe import LocalScene, safety_filter
from rawsafe.filter import structured
from rawsafe.filter.reference import RAY_PROGRAM
from rawsafe.filter.scene import quadric_rows
from rawsafe.io.scene_file import load_scene
from rawsafe.testing.degenerate import DEGENERATE_FAMILIES, degenerate_corpus
from rawsafe.testing.properties import degenerate_property

DATA = Path(__file__).parent / "data"


def _rows(scene: LocalScene):
    G = np.vstack([quadric_rows(scene.grid), quadric_rows(scene.goal[None])])
    return quadric_rows(scene.footprint.vertices), quadric_rows(scene.obstacles), G


def test_every_degenerate_family_is_answered_by_the_structured_back_end():
    """Ten seeded scenes per family: certified (exactly re-derived), no fallback, no SolverFailed."""
    for k, scene in enumerate(degenerate_corpus(11, 10 * len(DEGENERATE_FAMILIES))):
        assert degenerate_property(scene) == [], (k, DEGENERATE_FAMILIES[k % len(DEGENERATE_FAMILIES)])


def test_the_one_point_scene_is_answered_without_a_fallback():
    """One point 1.3 cm from a grid point: the optimum is a huge thin ellipse (R1 = 32, metric gap 1.7 mm)
    where the normal equations cannot push the dual residual below ~5e-7; the iterate that met the gap is
    taken as inaccurate, certified, and is no worse than SCS's answer (Clarabel fails on this scene)."""
    scene, _ = load_scene(DATA / "one_point_near_a_grid_point.json")
    st = safety_filter(scene)
    assert [a.solver for a in st.report.attempts] == ["STRUCTURED"] and st.report.paper_optimum
    assert st.report.attempts[0].status in ("optimal", "inaccurate") and st.verdict.safe
    ref = safety_filter(scene, backend="reference")
    assert st.objective <= ref.objective + 1e-7 * abs(ref.objective)


def test_a_point_near_the_sector_corner_is_answered_without_a_fallback():
    """From the paper's convex world (pair 14, cycle 15): one point 8 mm from the grid's corner (5 m, -60 deg).
    Both iterations broke down with the dual residual stalled at 2e-6, and the reference chain took 10 s (SCS,
    itself inaccurate); an inaccurate answer is now taken up to Clarabel's almost-solved bound, 1e-4."""
    scene, _ = load_scene(DATA / "one_point_near_the_sector_corner.json")
    res = safety_filter(scene)
    assert [a.solver for a in res.report.attempts] == ["STRUCTURED"] and res.verdict.safe
    assert res.report.attempts[0].status in ("optimal", "inaccurate")


def test_obstacles_on_the_grid_arc_make_the_program_unbounded():
    """Points on the FOV's outer arc, one on a grid point: d with f_d = |x|^2 - 25 keeps every constraint
    (<= 0 on the grid, >= 0 at the points, < 0 at the corners) while -log det(P + t d_P) -> -inf, yet
    the grid point under an obstacle stays at f >= 1, so no iterate shows the ray: the LP finds one."""
    bearings = np.radians([34.4, 60.0, -52.0])
    scene = LocalScene.build(5.0 * np.stack([np.cos(bearings), np.sin(bearings)], axis=1), goal=[1.5, -0.6])
    A, B, G = _rows(scene)
    d = structured._recession_direction(A, B, G)
    assert d is not None and abs(d[0] + d[2] - 1) < 1e-9
    assert (A @ d).max() <= 1e-9 and (B @ d).min() >= -1e-9 and (G @ d).max() <= 1e-9
    assert np.linalg.eigvalsh([[d[0], d[1]], [d[1], d[2]]]).min() >= -1e-9
    res = safety_filter(scene)
    assert res.report.attempts[0].status == "unbounded" and res.report.attempts[-1].solver == "STRUCTURED"
    assert not res.report.paper_optimum and res.verdict.safe
    bounded = LocalScene.build([[2.0, 0.0], [2.0, 1.0]], goal=[10.0, 0.0])
    assert structured._recession_direction(*_rows(bounded)) is None


def test_a_point_on_the_sector_corner_is_unbounded_along_a_rank_one_direction():
    """One point on the grid's corner (5 m, 60 deg) and a goal 31 m away: the only directions of unboundedness
    have rank-one d_P (f_d affine across the thin direction), which the cuts approach only in the limit, so
    d_P's smallest eigenvalue is accepted from -RECESSION_TOL (found by the degenerate fuzz campaign)."""
    corner = [5.0 * np.cos(np.radians(60.0)), 5.0 * np.sin(np.radians(60.0))]
    scene = LocalScene.build([corner], goal=[-4.4745, -30.7144])
    d = structured._recession_direction(*_rows(scene))
    assert d is not None and np.linalg.eigvalsh([[d[0], d[1]], [d[1], d[2]]]).min() < 1e-3   # nearly rank one
    res = safety_filter(scene)
    assert res.report.attempts[0].status == "unbounded" and res.report.attempts[-1].solver == "STRUCTURED"
    assert res.verdict.safe


def test_phase_one_finds_a_central_start_or_proves_there_is_none():
    """Max-margin LP with cuts of P >= I: with rb = 100 a strictly feasible theta (every row < -1, P - I > 0,
    r > -rb (1 - margin)); with rb = 3 none exists, which the relaxation proves: along the segment from the
    body's rear midpoint (-0.5, 0) to the grid point (5, 0), f <= -1 at both ends and f'' >= 2 (P >= I),
    so r = f(0) <= -1 - 0.5 * 5 = -3.5."""
    scene = LocalScene.build([], goal=[3.0, 1.0])
    A, _, G = _rows(scene)
    M = np.vstack([A, G])
    th, _, status, _ = structured._highest_r(M, 100.0)
    assert status == "optimal" and (M @ th).max() < -1.0 and th[5] > -100.0 * (1 - structured.R_BOUND_MARGIN)
    assert np.linalg.eigvalsh([[th[0] - 1, th[1]], [th[1], th[2] - 1]]).min() > 0
    th, _, status, _ = structured._highest_r(M, 3.0)
    assert th is None and status == "r cannot exceed -rb"


def test_far_points_take_the_min_trace_rule():
    """Points 300 m away: the program is unbounded and the min trace P rule starts from the phase-one LP (the
    ray scaled cannot reach r >= -rb; the old phase one diverged from it)."""
    bearings = np.radians([0.0, 90.0, 180.0, 270.0, 45.0])
    scene = LocalScene.build(300.0 * np.stack([np.cos(bearings), np.sin(bearings)], axis=1), goal=[3.0, 1.0])
    res = safety_filter(scene)
    assert res.report.program == "unbounded scene: min trace P" and res.verdict.safe
    assert [a.solver for a in res.report.attempts] == ["STRUCTURED", "STRUCTURED"]


def test_points_a_millimetre_behind_the_body_get_a_point_on_the_ray():
    """Points 1 mm behind the body, the grid ahead: the program is unbounded, and neither rule holds with
    r >= -100 (a quadric that steep needs r far below): both back-ends return a certified point of the ray."""
    scene = LocalScene.build([[-0.501, y] for y in np.linspace(-0.44, 0.44, 9)], goal=[4.0, 1.0])
    for backend in ("structured", "reference"):
        res = safety_filter(scene, backend=backend)
        assert res.report.program == RAY_PROGRAM and not res.report.paper_optimum and res.verdict.safe, backend


def test_repeated_points_are_kept_once():
    scene = LocalScene.build([[2.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 0.0]], goal=[10.0, 0.0])
    assert scene.obstacles.tolist() == [[2.0, 0.0], [2.0, 1.0]]
    assert degenerate_property(scene) == []
