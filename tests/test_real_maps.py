"""Occupancy images we did not draw, read as ROS maps: IR-SIM's own maps (the `irsim` extra installs them; ir-sim
is MIT-licensed): ``cave.png`` (500 x 500, black outlines, the 50 m cave world of IR-SIM's examples) and
``hm3d_2.png`` (an RGBA floor plan of a Habitat-Matterport 3D scene, anti-aliased outlines and hatching).
Each is checked against IR-SIM's own reading of the same file, then run in sound mode."""

from pathlib import Path

import numpy as np
import pytest

irsim_map = pytest.importorskip("irsim.world.map.image_map_generator")

from rawsafe.core.known_free import SensorAssumption  # noqa: E402
from rawsafe.io import WorldImport, load_ros_map  # noqa: E402
from rawsafe.world import sensor_assumption_violations  # noqa: E402

MAPS = Path(irsim_map.__file__).parent


def _ros_map(tmp_path: Path, image: Path, resolution: float) -> Path:
    """A map_server YAML for ``image`` (map_server's default thresholds, trinary)."""
    yaml = tmp_path / f"{image.stem}.yaml"
    yaml.write_text(f"image: {image}\nresolution: {resolution}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yaml


def _raster(world, shape: tuple[int, int], resolution: float) -> np.ndarray:
    """The world's obstacles (axis-aligned rectangles of whole cells) as a [x, y] grid of cells."""
    grid = np.zeros(shape, dtype=bool)
    for o in world.obstacles:
        (i0, j0), (i1, j1) = np.rint(o.vertices.min(0) / resolution), np.rint(o.vertices.max(0) / resolution)
        grid[int(i0):int(i1), int(j0):int(j1)] = True
    return grid


@pytest.mark.parametrize("image, resolution", [("cave.png", 0.1), ("binary_map_generator_hm3d/hm3d_2.png", 0.05)])
def test_irsims_maps_read_as_irsim_reads_them(tmp_path, image, resolution):
    """Every cell IR-SIM calls an obstacle (occupancy > 50 of 100, its threshold) is blocked here, and every cell
    blocked here is one IR-SIM gives occupancy > 19.6 (map_server's free threshold: grey anti-aliasing is unknown,
    so blocked); the rectangles fit S at the resolution (no sliver)."""
    path = MAPS / image
    world, report = load_ros_map(_ros_map(tmp_path, path, resolution), min_width=resolution)
    occupancy = irsim_map.ImageGridGenerator(path=str(path)).grid       # [x, y], 0..100, IR-SIM's own reading
    blocked = _raster(world, occupancy.shape, resolution)
    assert report == WorldImport() and blocked.any()
    assert (blocked | ~(occupancy > 50)).all()
    assert (~blocked | (occupancy > 19.6 - 1e-6)).all()
    assert sensor_assumption_violations(world, SensorAssumption(min_width=resolution)) == []


def test_the_ros_maps_example_drives_a_turtlebot3_in_irsims_cave(tmp_path):
    """examples/ros_maps.py draws pairs in free space and runs a TurtleBot3 in sound mode, its log verified
    --require sound (the example's exit 0 says so)."""
    import subprocess
    import sys

    from rawsafe.experiments.map_bench import draw_pairs

    example = Path(__file__).parents[1] / "examples" / "ros_maps.py"
    yaml = _ros_map(tmp_path, MAPS / "cave.png", 0.1)
    world, _ = load_ros_map(yaml, min_width=0.1)
    pairs = draw_pairs(world, 3, 1, 0.6, (3.0, 8.0))
    exact = np.array([[o.contains(p[None])[0] for o in world.obstacles] for s, g in pairs for p in (s, g)])
    assert len(pairs) == 3 and not exact.any()
    assert all(3.0 <= np.hypot(*(g - s)) <= 8.0 for s, g in pairs)
    args = [str(yaml), "--pairs", "1", "--seed", "1", "--min-width", "0.1", "--workers", "1", "--out", str(tmp_path)]
    run = subprocess.run([sys.executable, str(example), *args], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 episodes on 1 map(s) (TurtleBot3, diff-drive): logs certified 1, reached 1" in run.stdout
