"""Optional dependencies: a clear error naming the extra that installs a missing one."""

from __future__ import annotations

import importlib.util

from .errors import MissingExtra

#: extra -> (module it provides, what needs it)
EXTRAS = {
    "proofs": ("sympy", "the sympy proofs (rawsafe prove)"),
    "campaigns": ("hypothesis", "the property campaigns (rawsafe.testing, rawsafe fuzz)"),
    "distributed": ("distributed", "campaigns on a Dask cluster (rawsafe fuzz --scheduler)"),
    "experiments": ("ompl", "the RRT baselines of the paper's experiments (rawsafe reproduce)"),
    "meshes": ("trimesh", "Gazebo worlds' mesh collisions (rawsafe.io.load_sdf_world)"),
    "ros": ("yaml", "ROS maps and bags (rawsafe.io.load_ros_map)"),
    "shapely": ("shapely", "worlds to and from shapely geometries (rawsafe.world.shapely_io)"),
    "sign": ("cryptography", "signed episode logs (rawsafe keygen, run --sign, verify --key)"),
}


def require(extra: str) -> None:
    """Raise MissingExtra when the module of ``extra`` is not installed."""
    module, purpose = EXTRAS[extra]
    if importlib.util.find_spec(module) is None:
        raise MissingExtra(f"{purpose} need {module}: python3 -m pip install \"rawsafe[{extra}]\" "
                           f"(from a clone: python3 -m pip install \".[{extra}]\")")
