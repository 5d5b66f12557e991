"""Filter-level properties on random local scenes: every output passes the monitor; the mask is exact."""

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rawsafe import InfeasibleScene, _exact, safety_filter
from rawsafe._scenes import random_scene


@settings(max_examples=8)
@given(st.integers(0, 2**32 - 1), st.integers(0, 400))
def test_filter_output_passes_monitor_and_mask_is_exact(seed, n_points):
    scene = random_scene(np.random.default_rng(seed), n_points)
    try:
        res = safety_filter(scene)
    except InfeasibleScene:
        return  # a stop is the safe answer; the corpus test checks such scenes do not occur there
    assert res.verdict.safe
    F = res.ellipse.exact_coefficients()
    idx = np.random.default_rng(seed).choice(len(scene.grid), 64, replace=False)
    for j in idx:
        x, y = (Fraction(float(v)) for v in scene.grid[j])
        assert res.feasible[j] == (_exact.quadric_value(*F, x, y) < 0)
