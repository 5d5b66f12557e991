"""File formats: scenario and suite files (world, start, goal, parameters), robot-frame scene files, Gazebo
SDF worlds and ROS occupancy maps, and the episode log writer.

Loaders return data and name the file, the field and the value in every error; they import no planner.
"""

from .episode_log import EpisodeLog
from .meshes import Heights
from .scenario import (
    Scenario,
    Suite,
    default_scenario_path,
    is_suite_file,
    load_scenario,
    load_suite,
    scenario_footprint,
    scenario_fov,
    scenario_from_dict,
    suite_from_dict,
    write_suite,
)
from .scene_file import default_scene_path, load_scene, scene_from_dict
from .world_files import WorldImport, load_ros_map, load_sdf_world, load_world_file, skipped_summary

__all__ = ["EpisodeLog", "Heights", "Scenario", "Suite", "default_scenario_path", "default_scene_path", "is_suite_file",
           "load_ros_map", "load_scenario", "load_scene", "load_sdf_world", "load_suite", "load_world_file",
           "scenario_footprint", "scenario_fov", "scenario_from_dict", "scene_from_dict", "skipped_summary",
           "suite_from_dict", "WorldImport", "write_suite"]
