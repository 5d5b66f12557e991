"""The trusted core of rawsafe: numpy and the standard library only, and no solver.

Exact checks of the RAW safety argument (paper §IV-C) on whatever a planner proposes: the ellipse,
the body, obstacle points, motions (lines and arcs of a Reeds–Shepp car), the largest certified
time along a motion, the known-free map of the sound mode, JSON certificates that
:func:`verify_certificate` re-decides from scratch, and episode logs that :func:`verify_episode`
verifies as a whole.  ``import rawsafe.core`` loads nothing outside
this package but :mod:`rawsafe.errors` and :mod:`rawsafe.tolerances` (a test asserts it).
"""

from .bounds import ErrorBounds
from .certificate import certificate, verify_certificate
from .checks import BODY_LEVEL, OBSTACLE_LEVEL, SAFE_LEVEL, Check, Verdict, check_step, check_transition
from .drift import OdometryDrift
from .ellipse import Ellipse
from .episode import EpisodeVerdict, verify_episode
from .footprint import Disc, Footprint, Pose
from .known_free import KnownFree, SensorAssumption
from .motion import ArcMotion, LineMotion, Motion, TurnMotion
from .motion_check import check_motion, safe_duration

__all__ = ["ArcMotion", "BODY_LEVEL", "Check", "Disc", "Ellipse", "ErrorBounds", "EpisodeVerdict", "Footprint",
           "KnownFree", "LineMotion", "Motion", "OBSTACLE_LEVEL", "OdometryDrift", "Pose", "SAFE_LEVEL",
           "SensorAssumption", "TurnMotion", "Verdict", "certificate", "check_motion", "check_step",
           "check_transition", "safe_duration", "verify_certificate", "verify_episode"]
