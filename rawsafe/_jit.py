"""numba for the untrusted layers' inner loops (the `fast` extra; the trusted core never uses it).

``jit(f)`` compiles ``f`` with numba (cached next to its module) when numba is installed, and returns ``f``
unchanged otherwise.  ``AVAILABLE``: numba is installed and RAWSAFE_PURE_NUMPY is not 1 in the environment;
where it is False the numpy code runs.
"""

from __future__ import annotations

import os

try:
    import numba
except ImportError:     # the numpy code is used
    numba = None

AVAILABLE = numba is not None and os.environ.get("RAWSAFE_PURE_NUMPY", "") != "1"


def jit(f):
    return numba.njit(cache=True, error_model="numpy")(f) if numba is not None else f
