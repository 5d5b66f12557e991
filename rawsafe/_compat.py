"""Import paths of rawsafe 0.1's flat layout, kept working (each warns once with its new place).

``import rawsafe.monitor`` returns :mod:`rawsafe.core`, and likewise for the other old modules the
README documented; new code should import the new paths.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

#: old module -> new module
MOVED = {
    "rawsafe.monitor": "rawsafe.core",
    "rawsafe.certificate": "rawsafe.core.certificate",
    "rawsafe.known_free": "rawsafe.core.known_free",
    "rawsafe.sdp": "rawsafe.filter",
    "rawsafe.planner": "rawsafe.planning",
    "rawsafe.reeds_shepp": "rawsafe.planning.reeds_shepp",
    "rawsafe.train": "rawsafe.planning.train",
    "rawsafe.scenario": "rawsafe.io",
    "rawsafe.strategies": "rawsafe.testing.strategies",
    "rawsafe.properties": "rawsafe.testing.properties",
    "rawsafe.fuzz": "rawsafe.testing.fuzz",
}


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname, path=None, target=None):
        if fullname in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return None   # a fresh module, filled by exec_module

    def exec_module(self, module) -> None:
        warnings.warn(f"{module.__name__} moved to {MOVED[module.__name__]}", DeprecationWarning, stacklevel=3)
        target = importlib.import_module(MOVED[module.__name__])
        module.__dict__.update({k: v for k, v in vars(target).items() if not k.startswith("__")})
        module.__getattr__ = lambda name: getattr(target, name)


def install() -> None:
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedFinder())
