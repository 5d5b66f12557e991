"""Gazebo worlds whose walls and furniture are meshes: cut at the sensor's height, floors and ceilings dropped,
what cannot be imported refused in sound mode -- on meshes written by trimesh (STL, and COLLADA in centimetres)."""

import json
import math

import numpy as np
import pytest

pytest.importorskip("trimesh")
pytest.importorskip("shapely")

import shapely  # noqa: E402
import trimesh  # noqa: E402

from rawsafe.cli import main  # noqa: E402
from rawsafe.io import Heights, load_sdf_world  # noqa: E402
from rawsafe.io.meshes import cut_mesh  # noqa: E402

TB3 = ["--footprint", "[[-0.205, -0.155], [-0.205, 0.155], [0.077, 0.155], [0.077, -0.155]]", "--kinematics",
       "diff-drive", "--lidar", "0", "0.017493396", "360", "0.12", "3.5", "--lidar-offset", "-0.064", "0", "0"]


def _room() -> trimesh.Trimesh:
    """A 6 x 4 m room's four walls, 0.1 m thick and 2.5 m tall, as one mesh about its centre, a 1 m door in the
    south wall."""
    walls = [((6.1, 0.1, 2.5), (0.0, 2.0)), ((0.1, 4.1, 2.5), (-3.0, 0.0)), ((0.1, 4.1, 2.5), (3.0, 0.0)),
             ((2.5, 0.1, 2.5), (-1.75, -2.0)), ((2.5, 0.1, 2.5), (1.75, -2.0))]
    return trimesh.util.concatenate([trimesh.creation.box(size, trimesh.transformations.translation_matrix(
        (*xy, 1.25))) for size, xy in walls])


def _table_dae(path) -> None:
    """A table in centimetres (<unit meter="0.01">): four 5 cm legs 70 cm tall under a 80 x 60 cm top."""
    legs = [trimesh.creation.box((5, 5, 70), trimesh.transformations.translation_matrix((x, y, 35)))
            for x in (-35, 35) for y in (-25, 25)]
    top = trimesh.creation.box((80, 60, 4), trimesh.transformations.translation_matrix((0, 0, 72)))
    dae = trimesh.exchange.dae.export_collada(trimesh.util.concatenate([*legs, top])).decode()
    path.write_text(dae.replace("<asset>", '<asset><unit meter="0.01" name="centimeter"/>', 1))


def _model(name: str, pose: str, geometry: str, static: bool = True) -> str:
    return (f"<model name='{name}'><static>{str(static).lower()}</static><pose>{pose}</pose><link name='l'>"
            f"<collision name='c'><geometry>{geometry}</geometry></collision></link></model>")


def _house(tmp_path, extra: str = "") -> str:
    models = tmp_path / "models" / "room" / "meshes"
    models.mkdir(parents=True)
    _room().export(models / "room.stl")
    _table_dae(tmp_path / "table.dae")
    (tmp_path / "models" / "room" / "model.sdf").write_text(
        "<sdf version='1.6'><model name='room'><static>true</static><link name='l'><collision name='walls'>"
        "<geometry><mesh><uri>model://room/meshes/room.stl</uri></mesh></geometry></collision></link></model></sdf>")
    world = tmp_path / "house.world"
    world.write_text(
        "<sdf version='1.6'><world name='house'><include><uri>model://ground_plane</uri></include>"
        "<include><uri>model://room</uri><pose>10 5 0 0 0 0</pose></include>"
        + _model("table", "11 5.5 0 0 0 0.5", "<mesh><uri>table.dae</uri><scale>1 1 1</scale></mesh>")
        + _model("slab", "10 5 0.02 0 0 0", "<box><size>20 20 0.04</size></box>")
        + _model("ceiling", "10 5 2.6 0 0 0", "<box><size>7 5 0.2</size></box>")
        + extra + "</world></sdf>")
    return str(world)


def test_mesh_walls_and_furniture_are_cut_at_the_sensors_height_in_their_places(tmp_path):
    world, report = load_sdf_world(_house(tmp_path))
    assert report.missing == () and len(report.dropped) == 3         # the ground plane, the slab, the ceiling
    assert sum("below the ground clearance 0.05 m (floor)" in d for d in report.dropped) == 1
    assert sum("above the robot's height 0.2 m (ceiling)" in d for d in report.dropped) == 1

    def blocked(x, y):
        return not world.point_is_free(np.array([x, y]))

    assert blocked(10.0, 7.0) and blocked(7.0, 5.0) and blocked(13.0, 4.0)     # the walls, room at (10, 5)
    assert not blocked(10.0, 3.0) and blocked(8.5, 3.0)                         # the door, the wall beside it
    assert not blocked(10.0, 5.0) and not blocked(11.0, 5.5)    # the room's middle; under the table (top at 0.7 m)
    c, s = math.cos(0.5), math.sin(0.5)
    for lx, ly in ((-0.35, -0.25), (0.35, -0.25), (-0.35, 0.25), (0.35, 0.25)):  # the legs, cm read as cm
        assert blocked(11 + c * lx - s * ly, 5.5 + s * lx + c * ly)
    assert not blocked(11 + c * 0.5, 5.5 + s * 0.5)                            # beside the table
    walls = np.array([1.95, -2.05, 18.05, 12.05])            # the walls' extent + 5 m, give or take the 5 cm cells
    assert np.all(np.abs(np.array(world.bounds) - walls) <= 0.05 + 1e-9)


def test_the_cut_is_inside_the_imported_cells_and_they_meet_the_sensor_assumption():
    from rawsafe.core.known_free import SensorAssumption
    from rawsafe.world import World, sensor_assumption_violations
    from rawsafe.world.model import Polygon

    mesh = trimesh.creation.cylinder(0.3, 1.0, sections=40)      # a post 0.6 m across, cut at 0.2 m
    pose = trimesh.transformations.translation_matrix((1.234, -0.5, 0.5))
    cut = cut_mesh(mesh, pose, Heights(), 0.05)
    world = World((-5, -5, 5, 5), tuple(Polygon(v) for v in cut.polygons))
    disc = shapely.Point(1.234, -0.5).buffer(0.29)
    rng = np.random.default_rng(1)
    inside = [p for p in rng.uniform(-1, 1, (400, 2)) + (1.234, -0.5) if disc.contains(shapely.Point(p))]
    assert all(not world.point_is_free(p) for p in inside)                    # a superset of the cut...
    assert world.point_is_free(np.array([1.234 + 0.3 + 0.08, -0.5]))          # ...by less than a cell's diagonal
    assert sensor_assumption_violations(world, SensorAssumption(min_width=0.05)) == []


def test_a_tilted_box_is_cut_where_it_crosses_the_sensors_height(tmp_path):
    ramp = _model("ramp", "2 2 0.2 0 0.5 0", "<box><size>2 1 0.1</size></box>")     # pitched 0.5 rad about y
    world, report = load_sdf_world(_house(tmp_path, ramp))
    (wider,) = report.missing                           # its lower part reaches out under the lidar's plane
    assert wider.startswith("model ramp link l collision c (by") and "wider between 0.05 and 0.2 m" in wider
    # the slab's mid-plane crosses z = 0.2 at its centre: the cut is a strip about x = 2, 1 m long in y
    assert not world.point_is_free(np.array([2.0, 2.0])) and not world.point_is_free(np.array([2.0, 2.45]))
    assert world.point_is_free(np.array([2.6, 2.0])) and world.point_is_free(np.array([1.4, 2.0]))


def test_geometry_the_lidar_cannot_see_or_sees_narrower_is_missing(tmp_path):
    low = _model("step", "2 2 0.05 0 0 0", "<box><size>1 1 0.1</size></box>")     # 0..0.1 m: under the lidar
    ball = _model("ball", "3 3 0.1 0 0 0", "<sphere><radius>0.15</radius></sphere>")  # widest at 0.1 m, not 0.2
    world, report = load_sdf_world(_house(tmp_path, low + ball))
    assert report.missing[0].startswith("model step link l collision c: within the robot's heights 0.05-0.2 m but "
                                        "not at the sensor's 0.2 m")
    assert "model ball link l collision c (by" in report.missing[1] and "wider between" in report.missing[1]
    disc = [o for o in world.obstacles if hasattr(o, "radius")][0]
    assert disc.radius == pytest.approx(0.15)                                   # its widest, not its 0.2 m cut
    _, lower = load_sdf_world(_house(tmp_path / "b", low + ball), heights=Heights(0.1, 0.05, 0.3))
    assert lower.missing == ()                                                  # a lidar at 0.1 m sees both


def test_sound_mode_refuses_what_is_missing_unless_allowed_and_then_states_it(tmp_path, capsys):
    broken = tmp_path / "broken.stl"
    broken.write_bytes(b"solid nothing\nthis is not an stl\n")
    extra = _model("vase", "12 6 0 0 0 0", f"<mesh><uri>{broken}</uri></mesh>") + \
        "<include><uri>model://sofa_not_here</uri><pose>9 4 0 0 0 0</pose></include>"
    run = ["run", "--world", _house(tmp_path, extra), *TB3, "--start", "9", "4", "0", "--goal", "12", "4", "--quiet",
           "--out", str(tmp_path / "out")]
    assert main(run) == 2
    err = capsys.readouterr().err
    assert "2 thing(s) in it are not in the world as the robot would meet them" in err
    assert f"mesh {broken}" in err and "model://sofa_not_here" in err and "--allow-missing" in err
    assert "Traceback" not in err
    assert main([*run, "--allow-missing"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert len(summary["world_import"]["missing"]) == 2 and summary["status"] == "reached"
    header = json.loads((tmp_path / "out" / "steps.jsonl").read_text().splitlines()[0])
    assert any("sofa_not_here" in t for t in header["assumptions"]["world"])
    capsys.readouterr()
    assert main(["verify", str(tmp_path / "out" / "steps.jsonl"), "--require", "sound"]) == 0
    assert "save: include model://sofa_not_here" in capsys.readouterr().out


def test_sound_mode_reaches_and_certifies_in_a_mesh_house(tmp_path, capsys):
    run = ["run", "--world", _house(tmp_path), *TB3, "--start", "10", "3.5", "90", "--goal", "10", "6", "--quiet",
           "--out", str(tmp_path / "in")]
    assert main(run) == 0                                      # in through the door's 1 m
    assert main(["verify", str(tmp_path / "in" / "steps.jsonl"), "--require", "sound"]) == 0
    summary = json.loads((tmp_path / "in" / "summary.json").read_text())
    assert summary["status"] == "reached" and summary["world_import"]["missing"] == []


def test_height_flags_are_checked_and_go_with_gazebo_worlds(tmp_path, capsys):
    with pytest.raises(Exception, match="clearance"):
        Heights(sensor=0.2, clearance=0.3)
    with pytest.raises(Exception, match="robot"):
        Heights(sensor=0.2, robot=0.1)
    world = _house(tmp_path)
    assert main(["run", "--world", world, "--slice-height", "0.1", "--ground-clearance", "0.2", "--start", "10", "3.5",
                 "90", "--goal", "10", "6", "--quiet"]) == 2
    assert "heights.clearance" in capsys.readouterr().err
    from pathlib import Path

    yaml = Path(__file__).resolve().parent.parent / "examples" / "worlds" / "warehouse_map.yaml"
    assert main(["run", "--world", str(yaml), "--slice-height", "0.3", "--start", "3", "5", "0", "--goal", "14", "5",
                 "--quiet"]) == 2
    assert "cuts a Gazebo world" in capsys.readouterr().err


def test_a_wrapper_model_takes_its_includes_static_and_file_uris_resolve_as_gazebos_do(tmp_path):
    """The AWS worlds' pattern: <model> without <static> around an <include> of a static model whose mesh is
    file://models/NAME/... relative to the package (the model path's parent); a mesh nowhere is named."""
    pkg = tmp_path / "pkg"
    (pkg / "models" / "shelf" / "meshes").mkdir(parents=True)
    trimesh.creation.box((2.0, 0.4, 1.8), trimesh.transformations.translation_matrix((0, 0, 0.9))).export(
        pkg / "models" / "shelf" / "meshes" / "shelf.stl")
    (pkg / "models" / "shelf" / "model.sdf").write_text(
        "<sdf version='1.6'><model name='shelf'><link name='l'><collision name='c'><geometry><mesh>"
        "<uri>file://models/shelf/meshes/shelf.stl</uri></mesh></geometry></collision></link><static>1</static>"
        "</model></sdf>")
    (pkg / "worlds").mkdir()
    world = pkg / "worlds" / "shop.world"
    world.write_text("<sdf version='1.6'><world name='w'>"
                     "<model name='Shelf_001'><include><uri>model://shelf</uri></include>"
                     "<pose frame=''>3 1 0 0 0 1.5707963</pose></model>"
                     "<model name='Lamp'><static>1</static><link name='l'><collision name='c'><geometry><mesh>"
                     "<uri>file://models/lamp/lamp.dae</uri></mesh></geometry></collision></link></model>"
                     "</world></sdf>")
    w, report = load_sdf_world(world, model_path=[pkg / "models"])
    assert not w.point_is_free(np.array([3.0, 1.9])) and w.point_is_free(np.array([3.5, 1.0]))   # turned 90 deg
    assert len(report.missing) == 1 and "models/lamp/lamp.dae is in none of" in report.missing[0]


def test_a_pane_thinner_than_s_is_missing_and_without_shapely_named_by_its_model(tmp_path, capsys, monkeypatch):
    """A 1 cm pane: the lidar's rays may pass either side of it, so sound mode refuses it unless allowed (then it
    is imported as S-wide cells); where shapely cannot cut it, the sensor-assumption check names its model."""
    thin = _model("glass", "12 6 0.5 0 0 0", "<box><size>1.5 0.01 1</size></box>")     # a 1 cm pane
    run = ["run", "--world", _house(tmp_path, thin), *TB3, "--start", "10", "4", "90", "--goal", "10", "6", "--quiet",
           "--out", str(tmp_path / "o")]
    assert main(run) == 2
    assert "missing model glass link l collision c (by 0.0" in capsys.readouterr().err
    assert main([*run, "--allow-missing"]) == 0
    assert "narrower than the sensor assumption's 0.05 m" in json.loads(
        (tmp_path / "o" / "summary.json").read_text())["world_import"]["missing"][0]
    import rawsafe.io.world_files as world_files

    real = world_files.importlib.util.find_spec
    monkeypatch.setattr(world_files.importlib.util, "find_spec", lambda name: None if name == "shapely" else real(name))
    assert main([*run, "--allow-missing"]) == 2
    err = capsys.readouterr().err
    assert "(from model glass link l collision c): is 0.01 m wide" in err and "--min-width 0.01" in err
