import numpy as np

from rawsafe.filter import FieldOfView
from rawsafe.planning.policy import FEATURES, features, potential_map, shipped_policy
from rawsafe.planning.train import train


def test_features_ranges_and_meaning():
    grid = FieldOfView().grid()
    pts = np.array([[3.0, 0.0], [3.0, 0.2]])
    phi = features(grid, pts, np.array([10.0, 0.0]), 5.0)
    assert phi.shape == (len(grid), len(FEATURES))
    V, p1, p2, zeta = phi[:, 0], phi[:, 1], phi[:, 2], phi[:, 3]
    assert V.min() >= 0 and V.max() <= 1
    j_ahead = int(np.argmin(np.hypot(*(grid - [4.0, 0.0]).T)))
    assert zeta[j_ahead] == 1  # the straight line crosses the obstacle
    j_side = int(np.argmin(np.hypot(*(grid - [2.0, 2.5]).T)))
    assert zeta[j_side] == 0
    assert p2[j_ahead] > p2[j_side] and np.all(p1 <= 0)
    assert potential_map(grid, np.zeros((0, 2))).max() == 0


def test_greedy_choice_respects_the_mask():
    pol = shipped_policy()
    grid = FieldOfView().grid()
    phi = features(grid, np.zeros((0, 2)), np.array([10.0, 0.0]), 5.0)
    mask = np.zeros(len(grid), dtype=bool)
    mask[[5, 17, 300]] = True
    assert pol.choose(phi, mask) in (5, 17, 300)
    assert pol.choose(phi, np.zeros(len(grid), dtype=bool)) is None


def test_shipped_weights_are_reproduced_by_retraining():
    shipped = shipped_policy()
    again = train(seed=shipped.provenance["seed"])
    np.testing.assert_allclose(again.weights, shipped.weights, rtol=1e-9, atol=1e-9)
    assert shipped.provenance["command"].startswith("rawsafe train --seed")
    w = dict(zip(FEATURES, shipped.weights, strict=True))
    assert w["potential"] < 0 and w["zeta"] < 0 and w["progress"] > 0  # learned from the paper's reward
