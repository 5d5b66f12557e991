"""Simulated worlds and the ground truth: obstacles, collisions, clearance, world files.

Returns data; imports no planner and no solver.
"""

from .assumption import AssumptionViolation, sensor_assumption_violations
from .clearance import ClearanceMap, obstacle_distance
from .ground_truth import GROUND_TRUTH_STEP_M, motion_collides, validate_start_goal
from .model import Circle, Obstacle, Polygon, World, world_from_dict, world_to_dict
from .walkers import Crowd, Walker, world_at

__all__ = ["AssumptionViolation", "Circle", "ClearanceMap", "Crowd", "GROUND_TRUTH_STEP_M", "Obstacle", "Polygon",
           "Walker", "World", "motion_collides", "obstacle_distance", "sensor_assumption_violations",
           "validate_start_goal", "world_at", "world_from_dict", "world_to_dict"]
