import numpy as np
import pytest

from rawsafe import Ellipse, Footprint


@pytest.fixture
def unit_square() -> Footprint:
    return Footprint.square(1.0)


@pytest.fixture
def disc9() -> Ellipse:
    """f = |x|^2 - 9: the disc of radius 3 m; level -1 is radius sqrt(8)."""
    return Ellipse(np.eye(2), [0.0, 0.0], -9.0)


@pytest.fixture
def tilted() -> Ellipse:
    return Ellipse([[1.2, 0.1], [0.1, 2.0]], [-1.0, 0.3], -9.0)
