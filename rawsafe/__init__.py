"""rawsafe: the RAW safety filter (SDP), a trusted exact runtime monitor, and the RAW planner.

The trusted core (:mod:`rawsafe.monitor` and what it imports) needs numpy and the
standard library only; the solver stack is imported lazily by :func:`safety_filter`.
"""

from .certificate import certificate as certificate
from .certificate import verify_certificate as verify_certificate
from .ellipse import Ellipse as Ellipse
from .errors import InfeasibleScene as InfeasibleScene
from .errors import InvalidArgument as InvalidArgument
from .errors import RawsafeError as RawsafeError
from .errors import SolverFailed as SolverFailed
from .footprint import Footprint as Footprint
from .footprint import Pose as Pose
from .fuzz import Campaign as Campaign
from .fuzz import run_campaign as run_campaign
from .grid import FieldOfView as FieldOfView
from .monitor import Verdict as Verdict
from .monitor import check_motion as check_motion
from .monitor import check_step as check_step
from .monitor import check_transition as check_transition
from .monitor import safe_duration as safe_duration
from .motion import ArcMotion as ArcMotion
from .motion import LineMotion as LineMotion
from .planner import PlannerConfig as PlannerConfig
from .planner import run_episode as run_episode
from .properties import episode_property as episode_property
from .properties import filter_property as filter_property
from .properties import step_property as step_property
from .reeds_shepp import shortest_path as shortest_path
from .scenario import load_scenario as load_scenario
from .sdp import FilterResult as FilterResult
from .sdp import LocalScene as LocalScene
from .sdp import safety_filter as safety_filter
from .world import Circle as Circle
from .world import Polygon as Polygon
from .world import World as World

__all__ = [
    "ArcMotion", "Campaign", "certificate", "check_motion", "check_step", "check_transition", "Circle", "Ellipse",
    "episode_property", "FieldOfView", "filter_property", "FilterResult", "Footprint", "InfeasibleScene",
    "InvalidArgument", "LineMotion", "load_scenario", "LocalScene", "PlannerConfig", "Polygon", "Pose",
    "RawsafeError", "run_campaign", "run_episode", "safe_duration", "safety_filter", "shortest_path",
    "SolverFailed", "step_property", "Verdict", "verify_certificate", "World",
]
__version__ = "0.1.0"
