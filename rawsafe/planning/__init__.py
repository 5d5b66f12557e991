"""The planner (untrusted): sensing, the waypoint policy, Reeds–Shepp paths and the RAW loop.

Everything it proposes is certified by :mod:`rawsafe.core` before the robot acts on it.
"""

from .config import PlannerConfig
from .planner import Cycle, Planner, run_episode
from .policy import LinearPolicy, shipped_policy
from .records import EpisodeResult, EpisodeStatus, StepRecord
from .reeds_shepp import shortest_path
from .sensing import Lidar, NoReturn, RangeScan, RangeSensor, check_scan, scan_from_laserscan
from .simulated_error import SimulatedError

__all__ = ["Cycle", "EpisodeResult", "EpisodeStatus", "LinearPolicy", "NoReturn", "Planner", "PlannerConfig",
           "Lidar", "RangeScan", "RangeSensor", "StepRecord", "check_scan", "run_episode", "scan_from_laserscan",
           "SimulatedError", "shipped_policy", "shortest_path"]
