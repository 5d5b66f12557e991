"""The command shield: what it lets through is certified on the motion the plant executes, it slows, turns or
stops otherwise, it stops for good when the plant did something else, and its log verifies."""

import math

import numpy as np
import pytest

from rawsafe import Footprint, InvalidArgument, Lidar, Pose, Shield
from rawsafe.core.episode import verify_episode
from rawsafe.core.motion import ArcMotion, LineMotion, TurnMotion
from rawsafe.planning import RangeSensor
from rawsafe.world import Polygon, World, motion_collides

LIDAR = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=4.0)
BODY = Footprint.rectangle(0.4, 0.3, 0.2)
WALL = World((-10, -10, 10, 10), (Polygon([[2.0, -2.0], [2.3, -2.0], [2.3, 2.0], [2.0, 2.0]]),))


def _shield(plant="arc", **kw):
    lines = []
    return Shield(BODY, LIDAR, Pose(0.0, 0.0, 0.0), plant=plant, no_return="free", log=lines.append, **kw), lines


def test_the_plant_models_are_the_motions_a_unicycle_and_an_euler_step_execute():
    s, _ = _shield()
    assert s.motions(0.5, 0.0, 0.2) == [LineMotion(Pose(0, 0, 0), 0.1, 1)]
    assert s.motions(0.0, -1.0, 0.2) == [TurnMotion(Pose(0, 0, 0), 0.2, -1)]
    (arc,) = s.motions(-0.5, 1.0, 0.2)
    assert isinstance(arc, ArcMotion) and arc.gear == -1 and arc.turning_radius == 0.5
    assert arc.end.theta == pytest.approx(0.2)                        # theta' = w, whatever the gear
    line, turn = _shield("line-then-turn")[0].motions(0.5, 1.0, 0.2)
    assert line.length == 0.1 and turn.start == line.end and turn.angle == 0.2


def test_it_passes_slows_turns_and_stops_and_its_log_verifies():
    s, lines = _shield(goal=[3.0, 0.0])
    sensor = RangeSensor(lidar=LIDAR)
    pose, actions = Pose(0.0, 0.0, 0.0), []
    for _ in range(40):
        s.add_scan(sensor.ranges(WALL, pose), pose)
        d = s.filter(1.0, 0.0, 0.2, pose)                             # straight at the wall, 5 times a second
        actions.append(d.action)
        assert d.certified and motion_collides(WALL, BODY, list(d.motions) or [LineMotion(pose, 0.0)]) is None
        if d.motions:
            end = d.motions[-1].end
            pose = Pose(end.x, end.y, end.theta)
    assert actions[0] == "pass" and "slow" in actions and actions[-1] == "stop" and pose.x < 2.0 - 0.2
    s.close("stopped-safe", "at the wall")
    v = verify_episode(lines)
    assert v.verdict == "certified" and v.executed >= 5


def test_when_no_slower_proposal_is_certified_its_turn_alone_may_be(monkeypatch):
    s, _ = _shield()
    s.add_scan([math.inf] * 720, Pose(0.0, 0.0, 0.0))
    real = s.known.motion_clear

    def only_turns(footprint, motions, **kw):      # a map in which only turning on the spot stays in known cells
        check = real(footprint, motions, **kw)
        moves = any(not isinstance(m, TurnMotion) and m.length > 0 for m in motions)
        return type(check)(check.name, False, -1.0, check.unit, True, "moves") if moves else check

    monkeypatch.setattr(s.known, "motion_clear", only_turns)
    d = s.filter(1.0, 1.0, 0.2, Pose(0.0, 0.0, 0.0))
    assert d.action == "turn" and (d.v, d.w) == (0.0, 1.0) and d.certified
    assert s.filter(1.0, 0.0, 0.2, d.motions[-1].end).action == "stop"      # no turn in the proposal: stop


def test_a_plant_that_did_something_else_stops_it_for_good():
    s, lines = _shield()
    s.add_scan([math.inf] * 720, Pose(0.0, 0.0, 0.0))
    assert s.filter(0.5, 0.0, 0.2, Pose(0.0, 0.0, 0.0)).action == "pass"
    d = s.filter(0.5, 0.0, 0.2, Pose(0.11, 0.0, 0.0))                 # 1 cm past the certified 0.1 m
    assert d.action == "stop" and "more than the stated bounds allow" in d.reason and s.lost
    assert s.filter(0.5, 0.0, 0.2, Pose(0.1, 0.0, 0.0)).action == "stop"   # and it stays stopped
    s.add_scan([math.inf] * 720, Pose(0.11, 0.0, 0.0))               # a scan from elsewhere is not added
    s.close()
    assert verify_episode(lines).verdict == "certified"             # what it certified still verifies


def test_limits_and_bad_input():
    s, _ = _shield(limits=(-0.5, 0.5, -1.0, 1.0))
    s.add_scan([math.inf] * 720, Pose(0.0, 0.0, 0.0))
    d = s.filter(2.0, 3.0, 0.1, Pose(0.0, 0.0, 0.0))
    assert (d.v, d.w) == (0.5, 1.0)                                   # clipped as the plant would, then certified
    with pytest.raises(InvalidArgument, match="ranges"):
        s.add_scan([1.0] * 10, Pose(0.0, 0.0, 0.0))
    with pytest.raises(InvalidArgument, match="plant"):
        Shield(BODY, LIDAR, Pose(0, 0, 0), plant="teleport")
    car, _ = _shield(kinematics="car", turning_radius=0.5)
    car.add_scan([math.inf] * 720, Pose(0.0, 0.0, 0.0))
    assert car.filter(0.1, 1.0, 0.1, Pose(0.0, 0.0, 0.0)).action == "stop"      # 0.1 m radius: no car does that
    assert np.isfinite(car.trusted_range) and car.trusted_range <= LIDAR.range_max


def test_the_shield_in_irsim_around_its_own_controllers():
    """examples/shield_in_irsim.py: IR-SIM (an independent simulator) and its dash controller, which drives
    into obstacles unshielded; shielded, no collision, and every log verifies -- with pose and range errors
    too."""
    pytest.importorskip("irsim")
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    import shield_in_irsim

    assert shield_in_irsim.main(["--worlds", "3", "--controller", "dash"]) == 0
    assert shield_in_irsim.main(["--worlds", "2", "--controller", "rvo", "--seed", "1"]) == 0
    # a localiser's pose error and IR-SIM's own lidar noise, within the bounds the shield is told
    assert shield_in_irsim.main(["--worlds", "2", "--controller", "dash", "--pose-noise", "0.03", "0.6",
                                 "--range-std", "0.005"]) == 0
