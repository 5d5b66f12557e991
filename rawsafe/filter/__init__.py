"""The RAW safety filter (untrusted): the paper's SDP (§IV-B) and its two back-ends.

Every answer is certified by the trusted monitor (:mod:`rawsafe.core`) before it is returned;
cvxpy is imported only when the reference back-end runs.
"""

from .api import DEFAULT_BACKEND, Backend, safety_filter
from .grid import FieldOfView
from .reference import DEFAULT_CHAIN, ChainLink
from .result import FilterResult, SolveAttempt, SolveReport, SolveStatus
from .scene import LocalScene, quadric_rows

__all__ = ["Backend", "ChainLink", "DEFAULT_BACKEND", "DEFAULT_CHAIN", "FieldOfView", "FilterResult", "LocalScene",
           "SolveAttempt", "SolveReport", "SolveStatus", "quadric_rows", "safety_filter"]
