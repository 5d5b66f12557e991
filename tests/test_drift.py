"""Odometry drift (rawsafe.core.drift): the model, stamped evidence, the certificate against ground truth, the
verifier's checks, the simulated odometry and the shield."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rawsafe import Footprint, InvalidArgument, LineMotion, Polygon, Pose, Shield, TurnMotion, World, verify_episode
from rawsafe.core import drift as drift_module
from rawsafe.core.bounds import ErrorBounds
from rawsafe.core.drift import EvidenceStamps, OdometryDrift
from rawsafe.core.episode import verify_log
from rawsafe.core.known_free import KnownFree
from rawsafe.core.motion import ArcMotion
from rawsafe.io.episode_log import EpisodeLog
from rawsafe.planning.sensing import Lidar, RangeSensor
from rawsafe.planning.simulated_error import ErrorModel, SimulatedError
from rawsafe.world import motion_collides

TYPICAL = OdometryDrift(0.01, 0.02, math.radians(0.5), math.radians(1.0))
BODY = Footprint.rectangle(0.4, 0.3, 0.2)
FULL = np.linspace(-math.pi, math.pi, 720, endpoint=False)


def Box(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    return Polygon([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def test_the_model_is_typed_and_its_terms_add_up():
    for bad in ({"position_m": -0.1}, {"position_per_m": math.nan}, {"heading_rad": 11.0}, {"turn_radius_m": "1"}):
        with pytest.raises(InvalidArgument, match="bounds.odometry"):
            OdometryDrift(**bad)
    with pytest.raises(InvalidArgument, match="bounds.odometry"):
        ErrorBounds(odometry=(0.01, 0.02, 0.0, 0.0))
    assert TYPICAL.margin(2.0, 0.5) == pytest.approx(0.01 + 0.04 + (TYPICAL.heading_rad + 2 * TYPICAL.heading_rad_per_m)
                                                     * 0.5, rel=1e-9)
    assert TYPICAL.margin(math.inf, 0.5) == math.inf                # evidence never seen counts for nothing
    start = Pose(0.0, 0.0, 0.0)
    assert TYPICAL.travel([LineMotion(start, 1.5)]) == pytest.approx(1.5)
    assert TYPICAL.travel([TurnMotion(start, 2.0, -1)]) == pytest.approx(0.5)       # 0.25 m per rad
    assert TYPICAL.travel([ArcMotion(start, 1.0, 1, 1, 2.0)]) == pytest.approx(1.0 + 0.25 * 0.5)
    bands = TYPICAL.bands(0.3, 2.0)
    assert bands[0] == pytest.approx(float(TYPICAL.margin(0.0, 0.3)))
    assert all(b > a for a, b in zip(bands, bands[1:], strict=False))
    assert bands[-1] >= float(TYPICAL.margin(drift_module.OLDEST_BAND_AGE_M, 2.0)) or \
        len(bands) == drift_module.MAX_BANDS
    assert OdometryDrift().bands(0.3, 2.0) == (0.0,)
    assert "1 deg/m" in ErrorBounds(odometry=TYPICAL).describe()
    with pytest.raises(InvalidArgument, match="bands"):
        drift_module.check_bands([0.02, 0.01])


def test_stamps_keep_the_latest_reading_over_a_growing_box():
    st = EvidenceStamps((1000, 1000), (0.01, 0.02))
    st.stamp(0, np.array([10, 11]), np.array([10, 10]), 1.0)
    st.stamp(0, np.array([900]), np.array([5]), 2.0)            # far away: the box grows
    st.stamp(1, np.array([10]), np.array([10]), 3.0)
    assert st.readings(0, np.array([10, 11, 900, 500]), np.array([10, 10, 5, 500])).tolist() == [1.0, 1.0, 2.0,
                                                                                               -math.inf]
    assert st.readings(1, np.array([10]), np.array([10])).tolist() == [3.0]
    mask = st.usable(np.array([9, 9]), np.array([12, 12]), 2.9, np.full((3, 3), 0.1), OdometryDrift(0.0, 0.005))
    assert mask.tolist() == [[False] * 3, [False, True, False], [False, True, False]]   # band 0, 1.9 m old


def _scanned(bounds: ErrorBounds, world: World, at: Pose, cell: float = 0.05) -> KnownFree:
    """A known-free map with a free start disc and one full-circle scan of ``world`` from ``at`` at odometer 0."""
    known = KnownFree((-5.0, -5.0, 8.0, 5.0), cell, bounds=bounds)
    known.add_disc(at.position, 1.0)
    sensor = RangeSensor(lidar=Lidar(angle_min=-math.pi, angle_increment=math.radians(0.25), count=1440,
                                     range_max=6.0))
    scan = sensor.read(world, at, 0.0)
    known.add_scan(at.position, at.theta, sensor.ray_angles, np.minimum(scan.ranges, 6.0), 6.0, True, 0.0, 0.0)
    return known


def _worst_drift(term: str) -> tuple[OdometryDrift, float, callable]:
    """A model with one term, the travel it is used after, and the drift D (odometry frame -> truth) that term
    allows at its full size, aimed at the wall ahead (position terms) or the wall beside (heading terms)."""
    if term == "a":
        return OdometryDrift(0.2, 0.0, 0.0, 0.0), 0.0, lambda p: Pose(p.x + 0.2, p.y, p.theta)
    if term == "b":
        return OdometryDrift(0.0, 0.1, 0.0, 0.0), 2.0, lambda p: Pose(p.x + 0.2, p.y, p.theta)
    phi = 0.2

    def turn(p: Pose) -> Pose:          # a rotation by phi about the motion's start (the origin)
        return Pose(p.x * math.cos(phi) - p.y * math.sin(phi), p.x * math.sin(phi) + p.y * math.cos(phi),
                    p.theta + phi)
    return (OdometryDrift(0.0, 0.0, phi, 0.0), 0.0, turn) if term == "c" else \
        (OdometryDrift(0.0, 0.0, 0.0, 0.1), 2.0, turn)


def _without(term: str):
    """OdometryDrift.margin with one term left out (a mutant)."""
    def margin(self, age, lever):
        age = np.asarray(age, dtype=float)
        with np.errstate(invalid="ignore"):
            parts = {"a": self.position_m, "b": self.position_per_m * age, "c": self.heading_rad * lever,
                     "d": self.heading_rad_per_m * age * lever}
            out = sum(v for k, v in parts.items() if k != term) * (1 + 1e-12)
        return np.where(np.isfinite(age), out, np.inf)
    return margin


@pytest.mark.parametrize("term", ["a", "b", "c", "d"])
def test_the_drift_certificate_holds_at_every_terms_worst_and_each_term_is_needed(term, monkeypatch):
    """A wall ahead (position terms) or beside the path (heading terms); the scan taken where the odometry says
    the robot is, then the odometer advanced; the longest certified line is driven by the truth, which the drift
    moved by the whole of that term.  Certified motions never collide; a margin without the term collides."""
    wall = Box(3.0, -2.0, 3.5, 2.0) if term in "ab" else Box(0.0, 0.45, 5.0, 0.8)
    world = World((-5.0, -5.0, 8.0, 5.0), (wall,))
    model, travelled, truth = _worst_drift(term)
    start = Pose(0.0, 0.0, 0.0)

    def drive() -> tuple[float, object]:
        known = _scanned(ErrorBounds(odometry=model), world, start)
        known.advance(travelled)
        length, kept, check = known.clear_duration(BODY, [LineMotion(start, 4.0)], 4.0)
        assert check.passed
        true = LineMotion(truth(start), length)
        return length, motion_collides(world, BODY, [true])

    length, hit = drive()
    assert length > 0.3 and hit is None
    monkeypatch.setattr(OdometryDrift, "margin", _without(term))
    longer, hit = drive()
    assert longer > length and hit is not None


def test_evidence_ages_with_travel_not_with_time_and_the_odometer_never_runs_back():
    world = World((-5.0, -5.0, 8.0, 5.0), (Box(3.0, -2.0, 3.5, 2.0),))
    known = _scanned(ErrorBounds(odometry=TYPICAL), world, Pose(0.0, 0.0, 0.0))
    line = [LineMotion(Pose(0.0, 0.0, 0.0), 2.0)]
    assert known.motion_clear(BODY, line).passed
    assert known.motion_clear(BODY, line).passed            # standing still: as fresh as before
    known.advance(40.0)
    assert not known.motion_clear(BODY, line).passed         # 40 m later: too old for every band
    with pytest.raises(InvalidArgument, match="odometer"):
        known.advance(39.0)
    with pytest.raises(InvalidArgument, match="odometry"):
        known.ellipse_clear(__import__("rawsafe").Ellipse.from_axes([0.0, 0.0], [1.0, 1.0], 0.0, depth=2.0))
    with pytest.raises(InvalidArgument, match="bands"):
        KnownFree((0.0, 0.0, 1.0, 1.0), 0.1, bands=(0.01,))


def _drift_log(poses_odometers, bounds=None, motions=None):
    """A sound log of scans of open space (no return within range: free) at the given poses; ``motions`` per
    step (default: none)."""
    bounds = bounds or ErrorBounds(odometry=TYPICAL)
    lines: list[bytes] = []
    log = EpisodeLog(lines.append)
    known = KnownFree((-10.0, -10.0, 10.0, 10.0), 0.1, bounds=bounds)
    log.header(mode="sound", policy="test", footprint=BODY, start=Pose(0.0, 0.0, 0.0), goal=[5.0, 0.0],
               goal_tolerance=0.5, known=known, start_region=(np.zeros(2), 0.6), ray_angles=FULL, max_range=4.0,
               full_circle=True)
    for k, (pose, odometer) in enumerate(poses_odometers):
        m = (motions or {}).get(k, [])
        log.step(pose, m, ranges=np.full(len(FULL), math.inf), odometer=odometer)
    last = poses_odometers[-1][0]
    end = (motions or {}).get(len(poses_odometers) - 1)
    log.final(end[-1].end if end else last, "stopped-safe", "")
    return lines


def test_the_verifier_checks_odometer_readings_drift_jumps_and_standstill():
    o = Pose(0.0, 0.0, 0.0)
    line = LineMotion(o, 1.0)
    ok = _drift_log([(o, None), (Pose(1.03, 0.0, 0.0), None)], motions={0: [line]})
    v = verify_episode(ok)
    assert v.verdict == "certified", v.problems
    assert any("odometry drift <= 0.01 m + 0.02 m/m" in a for a in v.assumptions)
    assert "odometry pose" in " ".join(v.assumptions)
    # a jump beyond a + b s (+ no tracking stated): 1 cm + 2 cm after 1 m
    far = _drift_log([(o, None), (Pose(1.031, 0.0, 0.0), None)], motions={0: [line]})
    assert "more than the stated bounds allow" in " ".join(verify_episode(far).problems)
    # a pose that walks while nothing is driven: each jump within a, all of them beyond it
    walk = _drift_log([(Pose(0.009 * k, 0.0, 0.0), None) for k in range(4)])
    assert "standstill" in " ".join(verify_episode(walk).problems)
    # an odometer that reads less than the travel driven (the recorder's own reading given)
    lines: list[bytes] = []
    log = EpisodeLog(lines.append)
    known = KnownFree((-10.0, -10.0, 10.0, 10.0), 0.1, bounds=ErrorBounds(odometry=TYPICAL))
    log.header(mode="sound", policy="test", footprint=BODY, start=o, goal=[5.0, 0.0], goal_tolerance=0.5,
               known=known, start_region=(np.zeros(2), 0.6), ray_angles=FULL, max_range=4.0, full_circle=True)
    log.step(o, [line], ranges=np.full(len(FULL), math.inf))
    log._odometer = 0.5                                 # a recorder that under-counts
    log.step(line.end, [], ranges=np.full(len(FULL), math.inf))
    log.final(line.end, "stopped-safe", "")
    assert "less than the" in " ".join(verify_episode(lines).problems)


def test_a_header_without_its_bands_or_a_step_without_its_odometer_is_malformed():
    lines = _drift_log([(Pose(0.0, 0.0, 0.0), None)])
    text = [ln.decode() for ln in lines]
    import json

    from rawsafe.core.episode import encode_record

    header = json.loads(text[0])
    del header["known_free_grid"]["bands"]
    with pytest.raises(InvalidArgument, match="bands"):
        verify_log(encode_record(header) + b"\n" + b"\n".join(lines[1:]))
    step = json.loads(text[1])
    del step["odometer"]
    with pytest.raises(InvalidArgument, match="odometer"):
        verify_episode([lines[0], encode_record({**step, "prev": json.loads(text[0])["hash"]}), lines[2]])


def test_the_absolute_bounds_refuse_a_pose_that_walks_at_a_standstill():
    """Issue: 30 jumps of 0.1 m that drive nothing verified under e_p = 0.05 m; one true pose allows 2 e_p."""
    bounds = ErrorBounds(pose_m=0.05)
    walk = _drift_log([(Pose(0.09 * k, 0.0, 0.0), None) for k in range(3)], bounds=bounds)
    assert "standstill" in " ".join(verify_episode(walk).problems)
    still = _drift_log([(Pose(0.09 * (k % 2), 0.0, 0.0), None) for k in range(5)], bounds=bounds)
    assert verify_episode(still).verdict == "certified"


@pytest.mark.parametrize("worst", [False, True])
def test_the_simulated_odometry_stays_inside_the_model_for_every_pair(worst):
    world = World((-10.0, -10.0, 10.0, 10.0), (Box(2.0, -1.0, 2.5, 1.0),))
    error = SimulatedError(drift_m=0.01, drift_per_m=0.02, drift_rad=math.radians(0.5),
                           drift_rad_per_m=math.radians(1.0), tracking_m=0.02, seed=3, worst=worst)
    model = ErrorModel(error, world)
    rng = np.random.default_rng(1)
    true, odo, s = [Pose(0.0, 0.0, 0.0)], [Pose(0.0, 0.0, 0.0)], [0.0]
    for _ in range(40):
        m = LineMotion(true[-1], float(rng.uniform(0, 1))) if rng.random() < 0.6 else \
            TurnMotion(true[-1], float(rng.uniform(0, 1)), 1 if rng.random() < 0.5 else -1)
        driven = model.executed([m], odo[-1], true[-1])
        travelled = TYPICAL.travel([m]) + model.shift
        end = driven[-1].end
        true.append(Pose(end.x, end.y, end.theta))
        s.append(s[-1] + travelled)
        odo.append(model.odometry(true[-1], travelled))
    for i in range(len(true)):
        for j in range(i + 1, len(true)):
            rel_true = true[i].to_local(true[j].position[None])[0]
            rel_odo = odo[i].to_local(odo[j].position[None])[0]
            heading = math.remainder((odo[j].theta - odo[i].theta) - (true[j].theta - true[i].theta), 2 * math.pi)
            assert math.hypot(*(rel_odo - rel_true)) <= TYPICAL.jump_m(s[j] - s[i]) + 1e-12
            assert abs(heading) <= TYPICAL.jump_rad(s[j] - s[i]) + 1e-12


def test_the_shield_certifies_on_odometry_and_says_why_it_stopped():
    lidar = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=4.0)
    bounds = ErrorBounds(tracking_m=0.01, odometry=TYPICAL)
    lines: list[bytes] = []
    shield = Shield(BODY, lidar, Pose(0.0, 0.0, 0.0), no_return="free", log=lines.append, bounds=bounds)
    assert shield.start_region_radius > BODY.circumradius
    pose = Pose(0.0, 0.0, 0.0)
    for _ in range(20):
        shield.add_scan([math.inf] * 720, pose)
        d = shield.filter(0.5, 0.0, 0.1, pose, map_pose=Pose(pose.x + 0.03, pose.y, pose.theta))
        assert d.certified and d.action == "pass"
        end = d.motions[-1].end
        pose = Pose(end.x + 0.0005, end.y, end.theta)          # the odometry a little off the plant's end
    assert shield.odometer == pytest.approx(20 * 0.05, rel=1e-9)
    assert not shield.status.stopped and not shield.status.stuck
    with pytest.raises(InvalidArgument, match="status"):
        shield.close("crashed")
    shield.close("collided", "the caller saw a collision")
    assert b'"status":"collided"' in lines[-1]
    v = verify_episode(lines)
    assert v.verdict == "violated" and "collided" in " ".join(v.problems)


def test_the_shield_stops_for_good_on_odometry_that_jumps_beyond_the_model():
    lidar = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=4.0)
    shield = Shield(BODY, lidar, Pose(0.0, 0.0, 0.0), no_return="free", bounds=ErrorBounds(odometry=TYPICAL))
    shield.add_scan([math.inf] * 720, Pose(0.0, 0.0, 0.0))
    d = shield.filter(0.5, 0.0, 0.1, Pose(0.0, 0.0, 0.0))
    jumped = Pose(d.motions[-1].end.x + 0.05, 0.0, 0.0)        # 5 cm after 5 cm of travel: beyond 1 cm + 2 %
    shield.add_scan([math.inf] * 720, jumped)
    assert shield.lost and shield.status.lost and shield.status.stuck


def test_a_shield_boxed_in_says_it_is_stuck():
    lidar = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=4.0)
    shield = Shield(BODY, lidar, Pose(0.0, 0.0, 0.0), start_region_radius=0.27,
                    bounds=ErrorBounds(tracking_m=0.01, odometry=TYPICAL))
    shield.add_scan([0.28] * 720, Pose(0.0, 0.0, 0.0))          # walls all round, 0.28 m away
    d = shield.filter(0.5, 0.0, 0.1, Pose(0.0, 0.0, 0.0))
    status = shield.status
    assert d.action == "stop" and status.stopped and status.stuck and not status.lost
    assert status.stops_in_a_row == 1 and "no certified motion" in status.reason


def test_rawsafe_run_certifies_on_a_drifting_odometry(tmp_path, capsys):
    """The CLI end to end: the default world with a real robot's errors stated as odometry drift, the simulated
    robot erring worst-case inside them; the log verifies --require sound and names the drift model."""
    import json

    from rawsafe.cli import main

    out = tmp_path / "run"
    code = main(["run", "--odometry-drift", "0.01", "0.02", "0.5", "1", "--pose-error", "0.05", "1",
                 "--range-error", "0.03", "--tracking-error", "0.02", "--max-decel", "1", "--quiet", "--out",
                 str(out), "--simulate-error",
                 "drift=0.01,0.02,0.5,1 pose=0.05,1 range=0.03 tracking=0.02 seed=4 worst"])
    printed = capsys.readouterr().out
    assert code == 0 and "reached" in printed and "odometry drift <= 0.01 m + 0.02 m/m" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert "odometry drift" in json.dumps(summary)
    assert main(["verify", str(out / "steps.jsonl"), "--require", "sound"]) == 0
    assert "odometry pose and odometer reading" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["run", "--odometry-drift", "--quiet"])
    assert main(["run", "--odometry-drift", "0.01", "0.02", "0.5", "--quiet", "--out", str(tmp_path / "x")]) == 2
    assert "params.bounds.odometry" in capsys.readouterr().err


def test_a_scenario_states_odometry_drift_in_either_form():
    from rawsafe.io.scenario import scenario_bounds

    listed = scenario_bounds({"odometry": [0.01, 0.02, 0.5, 1.0]})
    named = scenario_bounds({"odometry": {"position_m": 0.01, "position_per_m": 0.02, "heading_deg": 0.5,
                                          "heading_deg_per_m": 1.0, "turn_radius_m": 0.25}})
    assert listed == named and listed.odometry.heading_rad == pytest.approx(math.radians(0.5))
    for bad in ([0.01, 0.02], {"position_m": 0.01}, [0.01, "b", 0.5, 1.0], [0.01, 0.02, -0.5, 1.0]):
        with pytest.raises(InvalidArgument, match="odometry"):
            scenario_bounds({"odometry": bad})
