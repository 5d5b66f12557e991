import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rawsafe import InvalidArgument, Pose, verify_certificate
from rawsafe.io import default_scenario_path, load_scenario
from rawsafe.planning import PlannerConfig, run_episode
from rawsafe.world import Polygon, World

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def all_certificates_valid(result):
    certs = [c for s in result.steps for c in s.certificates]
    return bool(certs) and all(verify_certificate(c).valid for c in certs)


def test_raw_reaches_the_goal_on_the_default_world_with_valid_certificates():
    sc = load_scenario(default_scenario_path())
    res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "raw", "paper"))
    assert res.status == "reached", res.reason
    assert res.collision_pose is None
    assert all_certificates_valid(res)
    s = res.steps[3]
    assert set(s.timings_ms) >= {"sensing", "features", "sdp", "monitor", "policy", "path", "delta_t"}
    assert 0 < s.dt <= 1.0 and s.solve["status"] == "optimal"


def test_corridor_awgs_collides_raw_does_not():
    sc = load_scenario(EXAMPLES / "corridor_dead_end.json")
    awgs = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "awgs", "paper"))
    raw = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "raw", "paper"))
    assert awgs.status == "collided"
    assert raw.status != "collided" and raw.collision_pose is None
    assert raw.status == "reached"


def test_bad_episode_input_is_rejected_before_the_run():
    world = World((0, 0, 10, 10), (Polygon([[4, 4], [6, 4], [6, 6], [4, 6]]),))
    with pytest.raises(InvalidArgument, match="start"):
        run_episode(world, Pose(4.5, 5, 0), [8, 8])
    with pytest.raises(InvalidArgument, match="goal"):
        run_episode(world, Pose(1, 1, 0), [5, 5])
    with pytest.raises(InvalidArgument, match="goal"):
        run_episode(world, Pose(1, 1, 0), [12, 5])
    with pytest.raises(InvalidArgument, match="mode"):
        PlannerConfig(mode="teleport")
    with pytest.raises(InvalidArgument, match="dt_max"):
        PlannerConfig(dt_max=2.0)


def test_unreachable_goal_ends_with_a_status():
    walled = World((0, 0, 12, 12), (Polygon([[6, 0], [7, 0], [7, 12], [6, 12]]),))
    res = run_episode(walled, Pose(2, 6, 0), [10, 6], PlannerConfig(max_steps=25, oscillation_window=15))
    assert res.status in ("step-limit", "oscillation", "stopped-safe")
    assert res.collision_pose is None
    assert len(res.steps) <= 25
    assert math.isfinite(res.path_length)


def test_world_frame_rounding_does_not_stop_the_robot():
    """Far from the origin the float frame change pushed an active corner 1.2e-10 past f = -1 (found by a
    paper-mode campaign); the planner now retries the world-frame ellipse scaled, which keeps {f <= 0}."""
    from pathlib import Path

    from rawsafe.io import load_scenario

    sc = load_scenario(Path(__file__).parent / "data" / "world_frame_rounding.json")
    cfg = replace(PlannerConfig.from_scenario(sc), paper_min_step=0.0)    # creep on, as the campaign did
    res = run_episode(sc.world, sc.start, sc.goal, cfg)
    assert res.status == "step-limit" and all(s.safe for s in res.steps)


def test_the_paper_agent_stops_instead_of_creeping():
    """The same scenario halves Delta-T each cycle near an obstacle (10, 5, 2.6, 1.3 mm, ...): with the default
    paper_min_step = 1 mm it stops, safe, naming the rule, having driven no step shorter than 1 mm."""
    sc = load_scenario(Path(__file__).parent / "data" / "world_frame_rounding.json")
    cfg = PlannerConfig.from_scenario(sc)
    res = run_episode(sc.world, sc.start, sc.goal, cfg)
    assert res.status == "stopped-safe" and "paper_min_step" in res.reason, res.reason
    driven = [s.dt for s in res.steps if s.dt > 0]
    assert driven and min(driven) >= cfg.paper_min_step and all(s.safe for s in res.steps if s.dt > 0)
    with pytest.raises(InvalidArgument, match="paper_min_step"):
        PlannerConfig(paper_min_step=-1.0)


def test_warm_start_drives_the_same_episode():
    """The previous cycle's ellipse as warm start changes the solver's work, not the answers: same poses."""
    import dataclasses

    sc = load_scenario(default_scenario_path())
    cfg = PlannerConfig.from_scenario(sc, "raw", "paper")
    cold = run_episode(sc.world, sc.start, sc.goal, cfg)
    warm = run_episode(sc.world, sc.start, sc.goal, dataclasses.replace(cfg, warm_start=True))
    assert warm.status == cold.status == "reached" and len(warm.steps) == len(cold.steps)
    for a, b in zip(cold.steps, warm.steps, strict=True):
        assert max(abs(u - v) for u, v in zip(a.pose, b.pose, strict=True)) <= 1e-6
    assert any("warm start" in s.solve["attempts"][0]["settings"] for s in warm.steps[1:] if s.solve)


def test_an_ellipse_moved_into_a_pose_frame_and_back_is_unchanged():
    from rawsafe import Ellipse
    from rawsafe.planning.planner import in_frame as _in_frame

    e = Ellipse([[2.0, 0.3], [0.3, 1.5]], [0.1, -0.2], -3.0)
    pose = Pose(3.0, -1.5, 0.7)
    back = _in_frame(e.transformed(*pose.as_tuple()), pose)
    assert abs(back.P - e.P).max() < 1e-12 and abs(back.q - e.q).max() < 1e-12 and abs(back.r - e.r) < 1e-12


def test_a_full_circle_fov_has_no_duplicate_bearing_and_its_scan_leaves_no_seam_behind():
    import numpy as np

    from rawsafe.filter.grid import FieldOfView
    from rawsafe.planning.planner import Planner

    fov = FieldOfView.from_degrees(half_angle_deg=180)
    angles = fov.angles()
    assert len(angles) == 360 and len(np.unique(np.round(fov.grid(), 9), axis=0)) == len(fov.grid())
    gaps = np.diff(np.append(angles, angles[0] + 2 * math.pi))
    assert np.allclose(gaps, math.radians(1.0))
    world = World((0, 0, 20, 20), ())
    planner = Planner(world, Pose(10, 10, 0), [18, 10], PlannerConfig(fov=fov, initial_free_radius=0.8))
    planner.sense(Pose(10, 10, 0))
    known = planner.known
    behind = [known.known[tuple(np.floor((np.array([10 - d, 10.05]) - known.origin) / known.cell).astype(int))]
              for d in (1.5, 3.0, 4.5)]
    assert all(behind)   # straight behind the robot, where the rays' seam lies
    ahead = PlannerConfig(initial_free_radius=0.8)   # the paper's 120 deg sector sees nothing behind
    p2 = Planner(world, Pose(10, 10, 0), [18, 10], ahead)
    p2.sense(Pose(10, 10, 0))
    assert not p2.known.known[tuple(np.floor((np.array([7.0, 10.05]) - p2.known.origin) / p2.known.cell)
                                    .astype(int))]


def test_the_summary_and_the_first_step_record_state_what_the_safety_claim_rests_on():
    world = World((0, 0, 20, 20), ())
    start = Pose(4, 10, 0)
    sound = run_episode(world, start, [12, 10], PlannerConfig(max_steps=2, initial_free_radius=0.9))
    stated = sound.summary()["assumptions"]
    assert stated["start_region"] == {"centre_m": [4.0, 10.0], "radius_m": 0.9, "stated_by": "initial_free_radius"}
    assert stated["sensor"]["min_width_m"] == 0.05 and stated["sensor"]["ray_gap_at_fov_radius_m"] < 0.05
    assert sound.steps[0].to_dict()["assumptions"] == stated and sound.steps[1].assumptions is None
    paper = run_episode(world, start, [12, 10], PlannerConfig(mode="paper", max_steps=1))
    assert "sensed" in paper.summary()["assumptions"]["holds_if"]
    assert PlannerConfig(mode="awgs").assumptions(start) == {"claim": "none (no safety filter)"}
    assert PlannerConfig().assumptions(start)["start_region"]["radius_m"] == pytest.approx(2**0.5 / 2 + 0.3)


@pytest.mark.parametrize("policy", ["paper", "memory"])
def test_stage_timings_do_not_nest(policy):
    from rawsafe.planning.planner import Planner
    from rawsafe.planning.records import Stopwatch

    sc = load_scenario(default_scenario_path())
    planner = Planner(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "paper", policy))
    cyc = planner.cycle(0, sc.start, None)      # a nested stage would raise, and the guard would stop the cycle
    assert cyc.stop == "" and {"sensing", "sdp", "policy", "path"} <= set(cyc.record.timings_ms)
    watch = Stopwatch()
    with pytest.raises(RuntimeError, match="inside"), watch.stage("policy"), watch.stage("features"):
        pass


def test_a_manoeuvre_cut_short_goes_on_from_where_the_robot_stopped():
    # corridors pair 11: at step 3 the certified prefix of a manoeuvre stops inside its first motion; the
    # rest of the manoeuvre started 29 cm away, and the robot jumped there (the chain check catches it).
    # A diff-drive base whose 1 s went on turning towards its waypoint lost the line after the turn and chose
    # anew, turning back and forth between pillars (tb3_sandbox); the rest of the cut motion is kept
    import dataclasses

    from rawsafe.core.motion import ArcMotion, LineMotion, TurnMotion
    from rawsafe.experiments.suites import build_suite
    from rawsafe.planning.planner import _chained, _rest_of_plan
    from rawsafe.testing.properties import episode_property

    a = LineMotion(Pose(0, 0, 0), 0.3)
    b = ArcMotion(a.end, 0.3, 1, 1, 1.0)
    assert _rest_of_plan([a, b], [a]) == [b]
    cut = a.truncated(0.2)
    rest = _rest_of_plan([a, b], [cut])
    assert _chained(cut.end, rest) and [type(m) for m in rest] == [LineMotion, ArcMotion]
    assert [m.length for m in rest] == pytest.approx([0.1, 0.3])
    assert np.allclose(rest[-1].end.as_tuple(), b.end.as_tuple(), atol=1e-12)
    turn = TurnMotion(Pose(1, 2, 0.5), 2.0, -1)
    line = LineMotion(turn.end, 1.5)
    rest = _rest_of_plan([turn, line], [turn.truncated(1.0)])
    assert [(type(m), m.length) for m in rest] == [(TurnMotion, 1.0), (LineMotion, 1.5)] and rest[0].turn == -1
    sc = build_suite("corridors").scenario(11)
    violations, summary = episode_property(dataclasses.replace(sc, params={**sc.params, "max_steps": 8}))
    assert violations == [], violations


def test_a_choice_that_returns_to_an_earlier_cycles_pose_is_taken_last():
    """A diff-drive base in tb3_sandbox turned +1 rad towards a waypoint it could not turn further to, then
    -1 rad back, for ever (two poses, 40 steps, "oscillation"): a motion ending where an earlier cycle started
    is chosen only when every other choice does the same."""
    from rawsafe.planning.planner import Planner, _pose_key

    sc = load_scenario(default_scenario_path())
    cfg = PlannerConfig.from_scenario(sc)
    first = Planner(sc.world, sc.start, sc.goal, cfg).cycle(0, sc.start, None)
    end = first.motions[-1].end
    again = Planner(sc.world, sc.start, sc.goal, cfg)
    again.visited.add(_pose_key(end))                    # as if a cycle had started there before
    other = again.cycle(0, sc.start, None)
    assert other.motions and _pose_key(other.motions[-1].end) != _pose_key(end)
    assert _pose_key(Pose(1.0, 2.0, math.pi - 1e-12)) == _pose_key(Pose(1.0, 2.0, -math.pi + 1e-12))
    assert _pose_key(Pose(1.0, 2.0, 2 * math.pi - 1e-12)) == _pose_key(Pose(1.0, 2.0, 0.0))


def test_under_odometry_drift_the_memory_policy_prefers_the_waypoint_it_need_not_turn_to(tmp_path):
    """Two waypoints of equal cost-to-go, one straight ahead, one 90 deg to the left: without drift the ranking
    is by score alone (a tie broken by order); with a turn cost of rho m/rad the left one pays rho pi/2."""
    from rawsafe.core.known_free import KnownFree
    from rawsafe.planning.navigation import MemoryPolicy, NavigationMap

    known = KnownFree((-5, -5, 5, 5), 0.1)
    known.add_disc(np.zeros(2), 4.0)
    nav = NavigationMap(known, np.zeros(2), np.array([0.0, 0.0]), 0.3)
    left_first = np.array([[0.0, 1.0], [1.0, 0.0]])             # both 1 m from the robot and from the goal
    feasible = np.array([True, True])
    plain = MemoryPolicy().rank(nav, left_first, np.zeros(2), 0.0, feasible)
    assert plain.scores[0] == plain.scores[1]
    turned = MemoryPolicy(0.25).rank(nav, left_first, np.zeros(2), 0.0, feasible)
    assert turned.order[0] == 1 and turned.scores[0] - turned.scores[1] == pytest.approx(0.25 * math.pi / 2)
