"""Stated error bounds: what the known-free map believes and what a motion is certified for, when the pose,
the ranges and the path are known only to within bounds (rawsafe.core.bounds)."""

import json
import math

import numpy as np
import pytest

from rawsafe import Circle, Footprint, InvalidArgument, LineMotion, Pose, Shield, World, verify_episode
from rawsafe.core import bounds as bounds_module
from rawsafe.core.bounds import ErrorBounds
from rawsafe.core.known_free import KnownFree
from rawsafe.planning.sensing import Lidar, RangeSensor
from rawsafe.world import obstacle_distance

LIDAR = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=5.0)
TYPICAL = ErrorBounds(pose_m=0.05, pose_rad=math.radians(1.0), range_m=0.03, tracking_m=0.02)


def _perturbed(rng, pose: Pose, b: ErrorBounds) -> Pose:
    """A pose within the bounds of ``pose`` (on their edge half the time: the worst case is at the edge)."""
    angle, scale = rng.uniform(0, 2 * math.pi), 1.0 if rng.random() < 0.5 else rng.random()
    return Pose(pose.x + scale * b.pose_m * math.cos(angle), pose.y + scale * b.pose_m * math.sin(angle),
                pose.theta + rng.choice([-1, 1]) * (1.0 if rng.random() < 0.5 else rng.random()) * b.pose_rad)


def _wrongly_free(world, known) -> int:
    """Known cells that meet an obstacle: some point of a 6 x 6 grid over the closed cell lies in one."""
    i, j = np.nonzero(known.known)
    u = np.linspace(0.0, 1.0, 6)
    offsets = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)
    corners = known.origin + known.cell * np.stack([i, j], 1).astype(float)
    points = (corners[:, None, :] + known.cell * offsets[None]).reshape(-1, 2)
    inside = obstacle_distance(world, points).reshape(len(i), -1) <= 0
    return int(inside.any(axis=1).sum())


def _scan_fields(seed):
    rng = np.random.default_rng(seed)
    for _ in range(8):
        world = World((-12, -12, 12, 12), tuple(Circle(rng.uniform(-7, 7, 2), float(rng.uniform(0.2, 0.8)))
                                                 for _ in range(30)))
        believed = Pose(*rng.uniform(-1, 1, 2), float(rng.uniform(-math.pi, math.pi)))
        if obstacle_distance(world, believed.position[None])[0] < 1.0:
            continue
        yield rng, world, believed


@pytest.mark.parametrize("seed", range(3))
def test_scans_taken_within_the_bounds_mark_only_free_cells(seed):
    """The scan is taken at a true pose within the bounds of the recorded one, its ranges off by up to the
    range bound; the map built from the recorded pose under the bounds marks no cell that meets an obstacle,
    while the exact map (no bounds) from the same evidence does -- the bounds are what makes it sound."""
    exact_wrong = 0
    for rng, world, believed in _scan_fields(seed):
        true = _perturbed(rng, believed, TYPICAL)
        ranges = RangeSensor(lidar=LIDAR).ranges(world, true)
        ranges = ranges + rng.choice([-1, 1], len(ranges)) * TYPICAL.range_m * rng.random(len(ranges))
        ranges = np.maximum(ranges, 0.0)
        for b in (TYPICAL, ErrorBounds()):
            known = KnownFree((-12, -12, 12, 12), 0.1, bounds=b)
            origin, heading = LIDAR.sensor_pose(believed)
            known.add_scan(origin, heading, LIDAR.ray_angles, ranges, LIDAR.trusted(0.05), True)
            wrong = _wrongly_free(world, known)
            if b is TYPICAL:
                assert wrong == 0 and known.known.sum() > 500
            else:
                exact_wrong += wrong
    assert exact_wrong > 0


def test_the_lever_arm_of_the_heading_error_is_needed(monkeypatch):
    """Mutation: with the heading error's lever arm left out of the scan margin, scans from poses 1 deg off
    mark cells that meet obstacles."""
    monkeypatch.setattr(ErrorBounds, "scan_margin", lambda self, offset, max_range: self.pose_m)
    wrong = 0
    for seed in range(3):
        for rng, world, believed in _scan_fields(seed):
            true = _perturbed(rng, believed, ErrorBounds(pose_m=0.0, pose_rad=TYPICAL.pose_rad))
            known = KnownFree((-12, -12, 12, 12), 0.1, bounds=ErrorBounds(pose_rad=TYPICAL.pose_rad))
            origin, heading = LIDAR.sensor_pose(believed)
            known.add_scan(origin, heading, LIDAR.ray_angles, RangeSensor(lidar=LIDAR).ranges(world, true),
                           LIDAR.trusted(0.05), True)
            wrong += _wrongly_free(world, known)
    assert wrong > 0


def test_a_motion_is_certified_for_every_pose_within_the_bounds():
    """Under bounds the body is grown by e_p + e_th (circumradius + L) + e_t: a line certified from the recorded
    pose, driven from any pose within the bounds (and tracked within e_t), stays in the known cells; without the
    growth a motion that grazes the unknown is certified although a robot within the bounds leaves them."""
    known = KnownFree((-5, -5, 5, 5), 0.05, bounds=TYPICAL)
    known.known[1:-1, 1:-1] = True
    known.known[:, 105:] = False                          # unknown from y = 0.25 m up
    body = Footprint.rectangle(0.4, 0.3, 0.2)              # half-width 0.15 m
    m = LineMotion(Pose(-1.0, 0.0, 0.0), 2.0)
    T, kept, check = known.clear_duration(body, [m], 2.0)
    margin = TYPICAL.motion_margin(body.circumradius, T)
    assert check.passed and 1.0 < T < 2.0 and 0.15 + margin <= 0.25
    exact = KnownFree((-5, -5, 5, 5), 0.05)
    exact.known[:] = known.known
    assert exact.motion_clear(body, [m]).passed           # the exact robot may drive it all
    rng = np.random.default_rng(2)
    for _ in range(200):                                   # robots within the bounds, along the certified prefix
        start = _perturbed(rng, kept[0].start, TYPICAL)
        for s in np.linspace(0, T, 30):
            p = Pose(start.x + s * math.cos(start.theta), start.y + s * math.sin(start.theta), start.theta)
            corners = body.at(p)
            corners[:, 1] += TYPICAL.tracking_m
            assert corners[:, 1].max() <= 0.25


def test_bounds_are_typed_and_described():
    assert ErrorBounds().exact and ErrorBounds().describe().startswith("exact pose and ranges")
    assert "pose error <= 0.05 m" in TYPICAL.describe()
    for bad in ({"pose_m": -0.1}, {"range_m": math.nan}, {"pose_rad": 11.0}, {"tracking_m": "1"}):
        with pytest.raises(InvalidArgument, match="bounds"):
            ErrorBounds(**bad)
    assert bounds_module.EXACT.jump([LineMotion(Pose(0.0, 0.0, 0.0), 3.0)]) == (0.0, 0.0)


def _bounded_shield(lines, **kw):
    return Shield(Footprint.rectangle(0.4, 0.3, 0.2), LIDAR, Pose(0.0, 0.0, 0.0), no_return="free",
                  log=lines.append, bounds=TYPICAL, **kw)


def test_a_shield_under_bounds_accepts_re_localisation_and_its_log_verifies():
    """Re-localised poses within the jump the bounds allow are taken (and recorded); the log verifies and
    states the bounds; a log whose header drops the bounds, or a jump beyond them, is refused."""
    lines = []
    s = _bounded_shield(lines)
    pose = Pose(0.0, 0.0, 0.0)
    for k in range(12):
        s.add_scan([math.inf] * 720, pose)
        d = s.filter(0.5, 0.2, 0.2, pose)
        assert d.certified and not s.lost
        end = d.motions[-1].end
        pose = Pose(end.x + 0.02 * (-1) ** k, end.y + 0.01, end.theta + 0.01 * (-1) ** k)   # re-localised
    s.close()
    assert s.relocalised >= 10
    v = verify_episode(lines)
    claims = dict(v.claims)
    assert v.verdict == "certified", v.problems
    assert "pose error <= 0.05 m" in claims["error bounds"] and claims["re-localisations"].startswith("1")
    records = [json.loads(line) for line in lines]
    from property_tests.episode_mutations import as_lines, reseal

    del records[0]["bounds"]                               # the same log claimed for the exact robot
    assert verify_episode(as_lines(reseal(records))).verdict == "violated"
    far = [json.loads(line) for line in lines]
    far[3]["pose"][0] += 0.2                               # a jump of 20 cm: beyond 2 e_p + e_th L + e_t
    assert verify_episode(as_lines(reseal(far))).verdict == "violated"


def test_a_jump_beyond_the_bounds_stops_the_shield():
    lines = []
    s = _bounded_shield(lines)
    s.add_scan([math.inf] * 720, Pose(0.0, 0.0, 0.0))
    d = s.filter(0.5, 0.0, 0.2, Pose(0.0, 0.0, 0.0))
    assert d.certified
    d = s.filter(0.5, 0.0, 0.2, Pose(0.1 + 0.2, 0.0, 0.0))
    assert d.action == "stop" and "more than the stated bounds allow" in d.reason and s.lost
    s.close()
    assert verify_episode(lines).verdict == "certified"


def test_episodes_with_errors_inside_the_stated_bounds_are_certified_and_without_bounds_are_not():
    """The default world with the simulated robot erring (worst case) within the typical bounds: it reaches the
    goal, its log (re-localisations included) certifies; the same errors with no bounds stated make a log the
    verifier refuses (its steps jump)."""
    from dataclasses import replace

    from rawsafe.io import load_scenario
    from rawsafe.io.scenario import default_scenario_path
    from rawsafe.planning import PlannerConfig, run_episode
    from rawsafe.planning.simulated_error import SimulatedError

    sc = load_scenario(default_scenario_path())
    error = SimulatedError(0.05, math.radians(1.0), 0.03, 0.02, seed=3, worst=True)
    for bounds, verdict in ((TYPICAL, "certified"), (ErrorBounds(), "violated")):
        lines = []
        res = run_episode(sc.world, sc.start, sc.goal, replace(PlannerConfig.from_scenario(sc), bounds=bounds),
                          log=lines.append, error=error)
        assert res.status != "collided" and verify_episode(lines).verdict == verdict
        if bounds is TYPICAL:
            assert res.status == "reached"
            true_end, logged = res.trajectory[-1], json.loads(lines[-1])["pose"]
            assert 0 < math.hypot(true_end.x - logged[0], true_end.y - logged[1]) <= 0.05 + 0.0175 + 0.02 + 1e-9


def test_the_command_line_states_bounds_and_simulates_errors(tmp_path, capsys):
    from rawsafe.cli import main

    out = tmp_path / "o"
    assert main(["run", "--quiet", "--out", str(out), "--pose-error", "0.05", "1", "--range-error", "0.03",
                 "--simulate-error", "pose=0.05,1 range=0.03 seed=2"]) == 0
    printed = capsys.readouterr().out
    assert "bounds   pose error <= 0.05 m" in printed and "errors   simulated: random errors up to 0.05 m" in printed
    assert main(["verify", str(out / "steps.jsonl"), "--require", "sound"]) == 0
    assert "error bounds: pose error <= 0.05 m" in capsys.readouterr().out
    assert main(["run", "--quiet", "--out", str(out)]) == 0
    assert "bounds   exact pose and ranges, the path followed exactly, instant stop" in capsys.readouterr().out
    for bad in (["--pose-error", "-1", "0"], ["--range-error", "nan"], ["--simulate-error", "pose=1"],
                ["--simulate-error", "speed=2"], ["--simulate-error", "latency=0.1"]):
        assert main(["run", "--quiet", "--out", str(tmp_path / "x"), *bad]) == 2, bad


def test_a_braking_shield_leaves_its_stopping_distance_in_known_free_space():
    """With braking stated (1 m/s^2), a shield driving at 1 m/s toward the end of what it has seen stops
    accepting the full command 0.5 m (v^2 / 2a) earlier than an instant-stop shield; each step records its
    speed, and the log verifies.  The same log claimed with weaker braking (a longer stopping motion), or
    with a speed stripped, does not."""
    from property_tests.episode_mutations import as_lines, reseal

    lidar = Lidar(angle_min=-math.pi / 2, angle_increment=math.radians(0.5), count=361, range_max=4.0)
    ends = {}
    for decel in (0.0, 1.0):
        lines = []
        s = Shield(Footprint.rectangle(0.4, 0.3, 0.2), lidar, Pose(0.0, 0.0, 0.0), no_return="free",
                   log=lines.append, bounds=ErrorBounds(decel=decel))
        s.add_scan([math.inf] * 361, Pose(0.0, 0.0, 0.0))          # free up to 4 m ahead, nothing more seen
        pose, passed = Pose(0.0, 0.0, 0.0), 0.0
        for _ in range(80):
            d = s.filter(1.0, 0.0, 0.05, pose)
            if d.action != "pass":
                break
            pose, passed = d.motions[-1].end, d.motions[-1].end.x
        s.close()
        ends[decel] = passed
        assert verify_episode(lines).verdict == "certified"
        if decel:
            records = [json.loads(line) for line in lines]
            speeds = [r["speed"] for r in records if r["record"] == "step" and r["executed"]]
            assert len(speeds) > 10 and speeds.count(1.0) == len(speeds) - 1 and 0 < speeds[-1] < 1   # then slowed
            weaker = [dict(r) for r in records]
            weaker[0]["bounds"] = {**weaker[0]["bounds"], "decel": 0.5}
            assert verify_episode(as_lines(reseal(weaker))).verdict == "violated"
            stripped = [{k: v for k, v in r.items() if k != "speed"} for r in records]
            assert verify_episode(as_lines(reseal(stripped))).verdict == "violated"
    assert ends[0.0] - ends[1.0] == pytest.approx(0.5, abs=0.06), ends
    with pytest.raises(InvalidArgument, match="arc"):
        Shield(Footprint.rectangle(0.4, 0.3, 0.2), lidar, Pose(0.0, 0.0, 0.0), plant="line-then-turn",
               bounds=ErrorBounds(decel=1.0))


def test_the_planner_with_braking_certifies_its_stopping_motions(tmp_path):
    from rawsafe.cli import main

    out = tmp_path / "b"
    assert main(["run", "--quiet", "--out", str(out), "--max-decel", "0.5"]) == 0
    records = [json.loads(line) for line in (out / "steps.jsonl").read_text().splitlines()]
    assert records[0]["bounds"]["decel"] == 0.5
    assert {r["speed"] for r in records if r["record"] == "step" and r["executed"]} <= {1.0, 0.5, 0.25}
    assert main(["verify", str(out / "steps.jsonl"), "--require", "sound"]) == 0


def test_the_range_bound_is_needed():
    """Ranges read 20 cm long (the worst a 20 cm bound allows): the map under that bound marks no cell that
    meets an obstacle; the same scans with the range bound left out do."""
    wrong = {0.2: 0, 0.0: 0}
    for seed in range(3):
        for _rng, world, pose in _scan_fields(seed):
            ranges = RangeSensor(lidar=LIDAR).ranges(world, pose)
            ranges = np.where(np.isfinite(ranges), ranges + 0.2, ranges)
            for delta in wrong:
                known = KnownFree((-12, -12, 12, 12), 0.1, bounds=ErrorBounds(range_m=delta))
                origin, heading = LIDAR.sensor_pose(pose)
                known.add_scan(origin, heading, LIDAR.ray_angles, ranges, LIDAR.trusted(0.05), True)
                wrong[delta] += _wrongly_free(world, known)
    assert wrong[0.2] == 0 and wrong[0.0] > 0, wrong


def _drive_at_a_wall(latency_told: float, latency: float = 0.05, dt: float = 0.1):
    """A robot at 1 m/s toward a wall 3 m ahead whose commands take effect ``latency`` s after their scan
    (the last command drives meanwhile), shielded by a shield told ``latency_told``: how many cycles the
    plant's own motion left the known-free cells, how far it got, and the log."""
    lidar = Lidar(angle_min=-math.radians(80), angle_increment=math.radians(0.5), count=321, range_max=4.0)
    lines = []
    s = Shield(Footprint.rectangle(0.4, 0.3, 0.2), lidar, Pose(0.0, 0.0, 0.0), no_return="free",
               log=lines.append, bounds=ErrorBounds(latency=latency_told))
    x, v_prev, outside = 0.0, 0.0, 0
    for _ in range(60):
        angles = lidar.ray_angles
        ranges = np.where(np.cos(angles) > 0, (3.0 - x) / np.maximum(np.cos(angles), 1e-9), np.inf)
        s.add_scan(np.minimum(ranges, np.inf), Pose(x, 0.0, 0.0))
        d = s.filter(1.0, 0.0, dt, Pose(x, 0.0, 0.0))
        driven = [m for m in (LineMotion(Pose(x, 0.0, 0.0), v_prev * latency),) if m.length > 0]
        start = driven[-1].end if driven else Pose(x, 0.0, 0.0)
        driven += [m for m in (LineMotion(start, d.v * (dt - latency)),) if m.length > 0]
        if driven and not s.known.motion_clear(s.footprint, driven).passed:
            outside += 1
        x, v_prev = (driven[-1].end.x if driven else x), d.v
        if s.lost:
            break
    s.close()
    return outside, x, lines, s


def test_a_shield_told_the_latency_certifies_what_a_delayed_plant_drives():
    """With the latency stated, the delayed plant's every motion stays in known-free cells and the shield's
    record of it (the last command for the latency, then the new one) is what it drove: the log verifies and
    states the latency.  Told no latency, the plant is not where the shield's motion ended: it stops for good."""
    outside, x, lines, s = _drive_at_a_wall(0.05)
    v = verify_episode(lines)
    assert outside == 0 and not s.lost and 2.0 < x < 3.0 - 0.2 and v.verdict == "certified"
    assert "latency <= 0.05 s" in dict(v.claims)["error bounds"]
    outside, x, _, s = _drive_at_a_wall(0.0)
    assert s.lost and x < 0.2
    with pytest.raises(InvalidArgument, match="latency"):
        _drive_at_a_wall(0.1)                                          # dt must exceed it


def test_the_tracking_bound_is_needed(monkeypatch):
    """Mutation: with the tracking error left out of the motion growth, the certified line is longer and a
    robot tracking 2 cm off it (within the bound) leaves the known cells."""
    known = KnownFree((-5, -5, 5, 5), 0.05, bounds=TYPICAL)
    known.known[1:-1, 1:-1] = True
    known.known[:, 105:] = False                          # unknown from y = 0.25 m up
    body, m = Footprint.rectangle(0.4, 0.3, 0.2), LineMotion(Pose(-1.0, 0.0, 0.0), 2.0)
    real = ErrorBounds.motion_margin
    monkeypatch.setattr(ErrorBounds, "motion_margin",
                        lambda self, circ, length: real(self, circ, length) - self.tracking_m)
    T, kept, _ = known.clear_duration(body, [m], 2.0)
    start = Pose(-1.0, 0.0, TYPICAL.pose_rad)             # the worst pose within the bounds, heading up
    start = Pose(start.x, start.y + TYPICAL.pose_m, start.theta)
    end = Pose(start.x + T * math.cos(start.theta), start.y + T * math.sin(start.theta), start.theta)
    assert body.at(end)[:, 1].max() + TYPICAL.tracking_m > 0.25
