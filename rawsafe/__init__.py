"""rawsafe: the RAW safety filter (SDP), a trusted exact runtime monitor, and the RAW planner.

Layers, each importing only from those before it::

    rawsafe.errors, rawsafe.tolerances, rawsafe.modes   vocabulary
    rawsafe.core         trusted: exact checks, certificates, known-free map (numpy + stdlib)
    rawsafe.world        simulated worlds and the ground truth
    rawsafe.filter       the SDP safety filter (untrusted; cvxpy only when the reference runs)
    rawsafe.io           scenario, suite and scene files
    rawsafe.planning     sensing, policy, Reeds–Shepp paths, the RAW loop (untrusted)
    rawsafe.experiments  the paper's experiments, benchmarks, corpora
    rawsafe.testing      hypothesis strategies, properties, campaigns

The names below are loaded on first use, so ``import rawsafe`` (or ``rawsafe.check_step``) loads
only what that name needs: the monitor's names load nothing outside :mod:`rawsafe.core`.
"""

from __future__ import annotations

import importlib
from typing import Any

from . import _compat

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS = {
    "ArcMotion": "rawsafe.core", "Check": "rawsafe.core", "Ellipse": "rawsafe.core", "Footprint": "rawsafe.core",
    "Disc": "rawsafe.core", "ErrorBounds": "rawsafe.core", "OdometryDrift": "rawsafe.core",
    "KnownFree": "rawsafe.core", "LineMotion": "rawsafe.core", "Pose": "rawsafe.core", "TurnMotion": "rawsafe.core",
    "SensorAssumption": "rawsafe.core", "Verdict": "rawsafe.core", "certificate": "rawsafe.core",
    "check_motion": "rawsafe.core", "check_step": "rawsafe.core", "check_transition": "rawsafe.core",
    "safe_duration": "rawsafe.core", "verify_certificate": "rawsafe.core", "verify_episode": "rawsafe.core",
    "EpisodeVerdict": "rawsafe.core",
    "InfeasibleScene": "rawsafe.errors", "InvalidArgument": "rawsafe.errors", "RawsafeError": "rawsafe.errors",
    "SolverFailed": "rawsafe.errors",
    "Mode": "rawsafe.modes",
    "Circle": "rawsafe.world", "Polygon": "rawsafe.world", "World": "rawsafe.world", "Walker": "rawsafe.world",
    "Backend": "rawsafe.filter", "FieldOfView": "rawsafe.filter", "FilterResult": "rawsafe.filter",
    "LocalScene": "rawsafe.filter", "safety_filter": "rawsafe.filter",
    "EpisodeLog": "rawsafe.io", "Scenario": "rawsafe.io", "load_scenario": "rawsafe.io",
    "load_world_file": "rawsafe.io", "WorldImport": "rawsafe.io", "Heights": "rawsafe.io",
    "EpisodeResult": "rawsafe.planning", "Planner": "rawsafe.planning", "PlannerConfig": "rawsafe.planning",
    "run_episode": "rawsafe.planning", "shortest_path": "rawsafe.planning", "RangeScan": "rawsafe.planning",
    "NoReturn": "rawsafe.planning", "scan_from_laserscan": "rawsafe.planning", "Lidar": "rawsafe.planning",
    "SimulatedError": "rawsafe.planning",
    "Shield": "rawsafe.shield", "Decision": "rawsafe.shield", "ShieldStatus": "rawsafe.shield",
    "Campaign": "rawsafe.testing.fuzz", "run_campaign": "rawsafe.testing.fuzz",
    "episode_property": "rawsafe.testing.properties", "filter_property": "rawsafe.testing.properties",
    "step_property": "rawsafe.testing.properties",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'rawsafe' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


_compat.install()
