"""Gazebo SDF worlds, ROS occupancy maps and LaserScan messages, read into rawsafe and driven in."""

import math
from pathlib import Path

import numpy as np
import pytest

from rawsafe import InvalidArgument, NoReturn, Pose, scan_from_laserscan
from rawsafe.cli import main
from rawsafe.io import load_ros_map, load_sdf_world
from rawsafe.planning import PlannerConfig, RangeSensor, run_episode
from rawsafe.world import Circle, Polygon

WORLDS = Path(__file__).resolve().parent.parent / "examples" / "worlds"


def test_a_gazebo_world_gives_its_static_boxes_and_cylinders_and_says_what_it_skipped():
    world, report = load_sdf_world(WORLDS / "warehouse.world")
    polygons = [o for o in world.obstacles if isinstance(o, Polygon)]
    circles = [o for o in world.obstacles if isinstance(o, Circle)]
    assert len(polygons) == 3 and len(circles) == 1
    shelf_a = min(polygons, key=lambda p: p.vertices[:, 1].min())          # model (8, 0) + collision (0, -3)
    assert np.allclose(shelf_a.vertices.min(axis=0), [7.5, -5.0])
    assert np.allclose(shelf_a.vertices.max(axis=0), [8.5, -1.0])
    crate = max(polygons, key=lambda p: p.vertices[:, 0].max())            # 1.2 x 0.8 at (14, -1), yaw 0.6
    edge = crate.vertices[1] - crate.vertices[0]
    assert np.allclose(crate.vertices.mean(axis=0), [14.0, -1.0])
    assert math.isclose(math.atan2(edge[1], edge[0]) % math.pi, (0.6 + math.pi) % math.pi, abs_tol=1e-9)
    assert np.allclose(circles[0].centre, [4.0, 2.0]) and circles[0].radius == 0.4
    assert [s.split(":")[0] for s in report.missing] == ["model forklift", "model statue link link collision "
                                                                           "collision"]
    assert "mesh model://statue/mesh.dae: model 'statue' is not in the model path" in report.missing[1]
    assert report.dropped == ("include model://ground_plane: Gazebo's ground plane (the floor)",
                              "include model://sun: Gazebo's sun (a light, no collision)")


def test_sdf_errors_name_the_file_and_the_element(tmp_path):
    bad = tmp_path / "bad.world"
    bad.write_text("<sdf><world><model")
    with pytest.raises(InvalidArgument, match="is not SDF"):
        load_sdf_world(bad)
    tilted = tmp_path / "tilted.world"
    tilted.write_text("<sdf><world><model name='m'><static>true</static><link name='l'><collision name='c'>"
                      "<pose>0 0 0 0.3 0 0</pose><geometry><cylinder><radius>1</radius><length>1</length>"
                      "</cylinder></geometry></collision>"
                      "</link></model><model name='n'><static>1</static><pose>1 2 x 0 0 0</pose></model></world></sdf>")
    with pytest.raises(InvalidArgument, match=r"model n pose.*6 numbers"):
        load_sdf_world(tilted)
    tilted.write_text(tilted.read_text().replace("<pose>1 2 x 0 0 0</pose>", "<pose>1 2 0 0 0 0</pose>"))
    with pytest.raises(InvalidArgument, match=r"no obstacle in the robot's plane \(0 dropped, 1 missing; model m "
                                              r".*a cylinder tilted.*--bounds X0 Y0 X1 Y1"):
        load_sdf_world(tilted)
    world, report = load_sdf_world(tilted, bounds=(-5, -5, 5, 5))
    assert world.obstacles == () and "a cylinder tilted out of the ground plane" in report.missing[0]


def test_a_ros_map_becomes_rectangles_of_its_occupied_cells():
    world, report = load_ros_map(WORLDS / "warehouse_map.yaml")
    assert world.bounds == (-2.0, -1.0, 18.0, 11.0) and report.missing == report.assumed == ()
    boxes = sorted((tuple(o.vertices.min(axis=0).round(9)), tuple(o.vertices.max(axis=0).round(9)))
                   for o in world.obstacles)
    assert boxes == [((0.0, 0.0), (2.0, 2.0)),            # the unknown patch, occupied by default
                     ((7.5, -1.0), (8.0, 4.0)), ((7.5, 6.0), (8.0, 11.0)),     # the wall, its 2 m door between
                     ((12.0, 7.5), (13.5, 9.0))]
    free, report = load_ros_map(WORLDS / "warehouse_map.yaml", unknown="free")
    assert len(free.obstacles) == 3 and "400 unknown cells: taken as free" in report.assumed[0]


def test_a_rotated_negated_map_and_bad_map_files(tmp_path):
    from PIL import Image

    img = np.zeros((4, 6), np.uint8)
    img[0, 0] = 255                                        # negate: 1 -> white is occupied
    Image.fromarray(img).save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text("image: m.png\nresolution: 0.5\norigin: [1.0, 2.0, 1.5707963267948966]\n"
                                     "negate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    world, _ = load_ros_map(tmp_path / "m.yaml")
    (box,) = world.obstacles
    # the cell at image row 0 (the top, y in [1.5, 2] m), column 0, rotated a quarter turn about the origin
    assert np.allclose(box.vertices.min(axis=0), [-1.0, 2.0]) and np.allclose(box.vertices.max(axis=0), [-0.5, 2.5])
    for text, field in (("image: m.png\nresolution: 0\norigin: [0, 0, 0]\n", "resolution"),
                        ("image: m.png\nresolution: 0.1\norigin: [0, 0]\n", "origin"),
                        ("resolution: 0.1\norigin: [0, 0, 0]\n", "image"),
                        ("image: none.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n", "image"),
                        ("image: m.png\nresolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n", "free_thresh")):
        (tmp_path / "b.yaml").write_text(text)
        with pytest.raises(InvalidArgument, match=field):
            load_ros_map(tmp_path / "b.yaml")


def _map(tmp_path, name, **meta):
    text = f"image: {name}\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\n"
    text += "".join(f"{k}: {v}\n" for k, v in meta.items())
    (tmp_path / "m.yaml").write_text(text)
    return load_ros_map(tmp_path / "m.yaml")[0]


def _cells(world):
    return round(sum(float(np.ptp(o.vertices[:, 0]) * np.ptp(o.vertices[:, 1])) for o in world.obstacles) / 0.25)


def test_maps_are_read_as_map_server_reads_them_never_with_walls_lost(tmp_path):
    """16-bit images (grey walls once clipped to white: 0 obstacles), raw mode (its 0..100 values, not shades),
    alpha (averaged in, trinary; not opaque is unknown, scale), and the refusal of what is not a map setting."""
    from PIL import Image

    wall = np.full((4, 6), 65535, np.uint16)
    wall[1, :] = 10000                                   # grey: occupancy 0.85 > 0.65 -> occupied
    (tmp_path / "m16.pgm").write_bytes(b"P5\n6 4\n65535\n" + wall.astype(">u2").tobytes())
    assert _cells(_map(tmp_path, "m16.pgm")) == 6
    raw = np.zeros((4, 6), np.uint8)
    raw[2, :3] = 100                                     # occupancy 100 %
    raw[3, 0] = 1                                        # 1 %: possibly occupied, not free
    raw[0, 0] = 200                                      # above 100: unknown
    Image.fromarray(raw).save(tmp_path / "raw.png")
    assert _cells(_map(tmp_path, "raw.png", mode="raw")) == 5
    assert _cells(_map(tmp_path, "raw.png")) == 24     # trinary: 0..100 are dark (occupied), 200 unknown
    la = np.zeros((4, 6, 2), np.uint8)
    la[..., 0], la[..., 1] = 255, 255                    # white and opaque: free
    la[0, :2, 1] = 0                                     # white but transparent
    Image.fromarray(la, "LA").save(tmp_path / "la.png")
    assert _cells(_map(tmp_path, "la.png")) == 2                      # trinary: (3 + 0) / 4 -> unknown
    assert _cells(_map(tmp_path, "la.png", mode="scale")) == 2        # scale: not opaque -> unknown
    for meta, field in (({"negate": "yes_please"}, "negate"), ({"negate": 2}, "negate"),
                        ({"mode": "probability"}, "mode")):
        with pytest.raises(InvalidArgument, match=field):
            _map(tmp_path, "la.png", **meta)
    Image.fromarray(np.zeros((2, 2), np.float32), "F").save(tmp_path / "f.tiff")
    with pytest.raises(InvalidArgument, match="image mode 'F'"):
        _map(tmp_path, "f.tiff")


def test_run_drives_in_a_gazebo_world_and_a_ros_map(tmp_path, capsys):
    import json

    run = ["run", "--world", str(WORLDS / "warehouse.world"), "--start", "0", "0", "0", "--goal", "16", "2", "--quiet",
           "--out", str(tmp_path / "sdf")]
    assert main(run) == 2                     # sound mode: a moving forklift and an unreadable statue, not in it
    err = capsys.readouterr().err
    assert "missing model forklift: not static" in err and "2 thing(s) in it are not in the world" in err
    assert "--allow-missing" in err
    assert main([*run, "--mode", "awgs"]) == 0                         # no certificate: nothing to assume
    assert main([*run, "--allow-missing"]) == 0
    summary = json.loads((tmp_path / "sdf" / "summary.json").read_text())
    assert summary["world_import"]["missing"][0].startswith("model forklift: not static")
    assert summary["world_import"]["dropped"] == {"Gazebo's ground plane (the floor)": 1,
                                                  "Gazebo's sun (a light, no collision)": 1}
    assert summary["world_import"]["heights_m"] == {"sensor": 0.2, "ground_clearance": 0.05, "robot": 0.2}
    capsys.readouterr()
    assert main(["verify", str(tmp_path / "sdf" / "steps.jsonl"), "--require", "sound"]) == 0
    verdict = capsys.readouterr().out
    assert "assumes: the world stands for the real one, save: model forklift: not static" in verdict
    assert "model statue link link collision collision: mesh model://statue/mesh.dae" in verdict
    assert main(["run", "--world", str(WORLDS / "warehouse_map.yaml"), "--start", "3", "5", "0", "--goal", "14", "5",
                 "--quiet", "--out", str(tmp_path / "map")]) == 0          # through the door
    assert main(["run", "--world", str(WORLDS / "warehouse_map.yaml"), "--quiet"]) == 2


def _laserscan(ranges, angle_min, angle_increment, stamp=1.5, range_min=0.1, range_max=5.0):
    from rosbags.typesys import Stores, get_typestore

    types = get_typestore(Stores.ROS2_HUMBLE).types
    sec = int(stamp)
    header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](
        sec=sec, nanosec=int(round((stamp - sec) * 1e9))), frame_id="laser")
    return types["sensor_msgs/msg/LaserScan"](
        header=header, angle_min=angle_min, angle_max=angle_min + angle_increment * (len(ranges) - 1),
        angle_increment=angle_increment, time_increment=0.0, scan_time=0.1, range_min=range_min,
        range_max=range_max, ranges=np.asarray(ranges, dtype=np.float32), intensities=np.zeros(0, np.float32))


def test_laserscan_values_are_read_as_rep_117_defines_them():
    pytest.importorskip("rosbags")
    rays = np.linspace(-0.5, 0.5, 5)
    msg = _laserscan([1.0, np.inf, 7.0, -np.inf, 0.05], -0.5, 0.25)
    scan = scan_from_laserscan(msg, rays, NoReturn.FREE)
    assert scan.stamp == 1.5 and np.array_equal(scan.angles, rays) and scan.no_return == NoReturn.FREE
    assert scan.ranges.tolist() == [1.0, math.inf, math.inf, 0.0, 0.0]   # above range_max: none; too close: 0 m
    with_nan = scan_from_laserscan(_laserscan([1.0, np.nan, 2.0, 2.0, 2.0], -0.5, 0.25), rays, NoReturn.FREE)
    assert with_nan.no_return == NoReturn.UNKNOWN and with_nan.info["nan_rays"] == 1   # a NaN ray is never free
    with pytest.raises(InvalidArgument, match="laserscan.angle_min"):
        scan_from_laserscan(_laserscan([1.0] * 5, -0.5, 0.26), rays)
    with pytest.raises(InvalidArgument, match="laserscan"):
        scan_from_laserscan(object(), rays)


def test_the_planner_drives_on_laserscan_messages():
    """A sensor that packs the simulated ranges into real sensor_msgs/LaserScan messages (rosbags types, float32
    ranges, inf beyond range_max): the planner reaches the default world's goal on them in sound mode."""
    pytest.importorskip("rosbags")
    from rawsafe.io import default_scenario_path, load_scenario

    sc = load_scenario(default_scenario_path())
    base = PlannerConfig.from_scenario(sc)
    sim = RangeSensor(base.fov, base.sensor_resolution)
    rays = sim.ray_angles

    def lidar(pose: Pose, k: int):
        r = sim.ranges(sc.world, pose)
        msg = _laserscan(r, float(rays[0]), float(rays[1] - rays[0]), stamp=0.1 * (k + 1), range_max=base.fov.radius)
        return scan_from_laserscan(msg, rays, NoReturn.FREE)

    from dataclasses import replace

    res = run_episode(sc.world, sc.start, sc.goal, replace(base, sensor=lidar))
    assert res.status == "reached" and res.collision_pose is None


def test_sdf_nesting_static_inheritance_includes_and_the_state_block(tmp_path, capsys):
    """A nested model composes with its parent and inherits its static; <state> (what Gazebo saves) is not read
    as models; <include> resolves model:// in the model path at the include's pose; what does not resolve is
    reported; a world without walls runs with --bounds."""
    box = "<collision name='c'><geometry><box><size>1 1 1</size></box></geometry></collision>"
    (tmp_path / "models" / "crate").mkdir(parents=True)
    (tmp_path / "models" / "crate" / "model.config").write_text("<model><name>crate</name><sdf>crate.sdf</sdf></model>")
    (tmp_path / "models" / "crate" / "crate.sdf").write_text(
        f"<sdf version='1.6'><model name='crate'><static>true</static><link name='l'>{box}</link></model></sdf>")
    (tmp_path / "w.world").write_text(
        "<sdf version='1.6'><world name='w'>"
        f"<model name='shelf'><static>true</static><pose>9 1 0 0 0 0</pose>"
        f"<model name='part'><pose>1 0 0 0 0 0</pose><link name='l'>{box}</link></model></model>"
        "<include><uri>model://crate</uri><name>crate_1</name><pose>3 4 0 0 0 0</pose></include>"
        "<include><uri>model://missing</uri></include>"
        "<state world_name='w'><model name='shelf'><pose>0 0 0 0 0 0</pose></model>"
        "<model name='ghost'><pose>1 1 0 0 0 0</pose></model></state>"
        "</world></sdf>")
    world, report = load_sdf_world(tmp_path / "w.world")
    centres = sorted(tuple(np.round(o.vertices.mean(axis=0), 9).tolist()) for o in world.obstacles)
    assert centres == [(3.0, 4.0), (10.0, 1.0)]                  # the child at parent (9, 1) + (1, 0)
    assert list(report.missing) == [f"include model://missing: model 'missing' is not in the model path "
                       f"({tmp_path}, {tmp_path / 'models'}, {tmp_path.parent / 'models'}; rawsafe run --model-path "
                       "DIR or GAZEBO_MODEL_PATH)"]
    (tmp_path / "empty.world").write_text("<sdf version='1.6'><world name='e'></world></sdf>")
    assert main(["run", "--world", str(tmp_path / "empty.world"), "--start", "1", "1", "0", "--goal", "4", "1",
                 "--quiet", "--out", str(tmp_path / "o")]) == 2
    assert "--bounds" in capsys.readouterr().err
    assert main(["run", "--world", str(tmp_path / "empty.world"), "--bounds", "0", "0", "6", "3", "--start", "1.5",
                 "1.5", "0", "--goal", "4", "1.5", "--quiet", "--out", str(tmp_path / "o")]) == 0
    near_wall = ["run", "--world", str(tmp_path / "empty.world"), "--bounds", "0", "0", "6", "3", "--start", "1.5",
                 "0.6", "45", "--goal", "4", "1.5", "--quiet", "--out", str(tmp_path / "w")]
    capsys.readouterr()
    assert main(near_wall) == 2 and "puts the body outside the world's bounds x 0..6, y 0..3 m" in \
        capsys.readouterr().err                                                                  # the 1 m square
    small = ["--footprint", "[[-0.205, -0.155], [-0.205, 0.155], [0.077, 0.155], [0.077, -0.155]]"]
    assert main(near_wall + small) == 0           # the start is checked for the body given, not the default


def test_fine_maps_meet_the_sensor_assumption_by_blocks_not_slivers(tmp_path):
    """At 0.025 m a wall three cells thick (7.5 cm) is wider than S's 5 cm: imported as rows of 2 x 2 blocks it
    passes (as runs of single rows it would be 2.5 cm slivers); a one-cell wall is named; the union of the
    rectangles is the blocked cells exactly; a 0.05 m map passes despite its float coordinates."""
    from PIL import Image

    from rawsafe.core.known_free import SensorAssumption
    from rawsafe.io.world_files import _rectangles, _wide_rectangles
    from rawsafe.world.assumption import sensor_assumption_violations

    img = np.full((80, 80), 255, np.uint8)
    img[20:23, 10:70] = 0                                  # a 3-cell wall
    img[40:70, 30:33] = 0                                  # another, vertical
    Image.fromarray(img).save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text("image: m.png\nresolution: 0.025\norigin: [0.0, 0.0, 0.0]\n")
    world, _ = load_ros_map(tmp_path / "m.yaml")
    assert sensor_assumption_violations(world, SensorAssumption()) == []
    band = np.zeros((80, 80), bool)
    for i in range(50):
        band[25 + i, 20 + i:24 + i] = True                # a diagonal wall 4 cells wide: every row shifted
    rows = [r for r in _rectangles(band) if r[1] - r[0] < 2]
    assert len(rows) > 20                                  # as runs of rows: slivers one cell (2.5 cm) high
    img[band] = 0
    Image.fromarray(img).save(tmp_path / "m.png")
    world, _ = load_ros_map(tmp_path / "m.yaml")
    assert len(sensor_assumption_violations(world, SensorAssumption())) <= 2      # at most its two jagged ends
    img[band] = 255
    img[60, 50:75] = 0                                     # a one-cell (2.5 cm) wall
    Image.fromarray(img).save(tmp_path / "m.png")
    world, _ = load_ros_map(tmp_path / "m.yaml")
    bad = sensor_assumption_violations(world, SensorAssumption())
    assert len(bad) == 1 and "0.025 m wide" in str(bad[0])
    assert sensor_assumption_violations(world, SensorAssumption(min_width=0.025)) == []
    (tmp_path / "c.yaml").write_text("image: m.png\nresolution: 0.05\norigin: [-10.0, -10.0, 0.0]\n")
    assert sensor_assumption_violations(load_ros_map(tmp_path / "c.yaml")[0], SensorAssumption()) == []
    rng = np.random.default_rng(0)
    for _ in range(100):
        blocked = rng.random((int(rng.integers(1, 25)), int(rng.integers(1, 25)))) < rng.uniform(0.3, 0.9)
        union = np.zeros_like(blocked)
        for top, bottom, j, k in _wide_rectangles(blocked, int(rng.integers(1, 5))):
            assert blocked[top:bottom, j:k].all()
            union[top:bottom, j:k] = True
        assert (union == blocked).all()


def test_each_refusal_names_the_fix_and_following_it_runs(tmp_path, capsys):
    """A 3 cm map: S's width, then the ray spacing the default sensor needs, then the run -- each message names
    the next command; --trusted-range alone names the default sensor as a lidar."""
    import re

    img = np.full((200, 300), 254, np.uint8)
    img[[0, -1], :], img[:, [0, -1]] = 0, 0
    img[60:140, 150] = 0                                   # a wall one 3 cm cell thick
    (tmp_path / "m.pgm").write_bytes(b"P5\n300 200\n255\n" + img.tobytes())
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.03\norigin: [0.0, 0.0, 0.0]\n")
    run = ["run", "--world", str(tmp_path / "m.yaml"), "--start", "1.5", "3", "0", "--goal", "7.5", "3", "--quiet",
           "--out", str(tmp_path / "o")]
    assert main(run) == 2
    err = capsys.readouterr().err
    assert "S holds with min_width 0.03 m, the narrowest of them (rawsafe run --min-width 0.03" in err
    assert main([*run, "--min-width", "0.03"]) == 2
    err = capsys.readouterr().err
    lidar = re.search(r"rawsafe run (--lidar [-0-9. ]+ --trusted-range [0-9.]+)", err)
    assert "4.4 cm between rays at the trusted range 5 m" in err and lidar
    assert main([*run, "--trusted-range", "3"]) == 2
    assert "the default sensor is --lidar -1.0472 0.00872665 241 0 5" in capsys.readouterr().err
    assert main([*run, "--min-width", "0.03", *lidar.group(1).split()]) == 0
    assert main(["verify", str(tmp_path / "o" / "steps.jsonl"), "--require", "sound"]) == 0


def test_the_examples_end_bad_input_in_one_line_and_exit_2(tmp_path):
    import subprocess
    import sys

    (tmp_path / "m.yaml").write_text("image: gone.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n")
    (tmp_path / "cut.pgm").write_bytes(b"P5\n300 200\n255\n" + bytes(100))           # truncated
    (tmp_path / "t.yaml").write_text("image: cut.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n")
    example = Path(__file__).resolve().parent.parent / "examples" / "ros_maps.py"
    for bad in ("m.yaml", "t.yaml"):
        done = subprocess.run([sys.executable, str(example), str(tmp_path / bad)], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        assert done.stderr.startswith(f"ros_maps.py: invalid input: {tmp_path / bad}: image")


def test_a_scenario_naming_a_gazebo_world_is_held_to_what_it_lacks(tmp_path, capsys):
    import json
    import shutil

    shutil.copy(WORLDS / "warehouse.world", tmp_path / "warehouse.world")
    (tmp_path / "s.json").write_text(json.dumps({"world": "warehouse.world", "start": [0, 0, 0], "goal": [16, 2]}))
    assert main(["run", str(tmp_path / "s.json"), "--quiet", "--out", str(tmp_path / "o")]) == 2
    assert "missing model forklift: not static" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "s.json"), "--allow-missing", "--quiet", "--out", str(tmp_path / "o")]) == 0
    header = json.loads((tmp_path / "o" / "steps.jsonl").read_text().splitlines()[0])
    assert header["assumptions"]["world"][0].startswith("model forklift: not static")
