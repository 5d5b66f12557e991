"""The learned waypoint policy (paper §III-B): features per grid point, linear Q, greedy choice, trainer.

Decisions the paper leaves open (docs/site/decisions.md):

* Potential map: V_j = max_i exp(-|gamma_j - z_i|^2 / (2 sigma^2)), sigma = 0.5 m, so V in [0, 1],
  1 on an obstacle point, ~0 far from every point; V = 0 when nothing is sensed.
* Goal-progress features: p1_j = -|g - gamma_j| / R_FOV (distance left to the goal after the
  waypoint, 0 at the goal) and p2_j = cos of the angle between gamma_j and g (heading to the goal).
* zeta_j = 1 when a sensed point lies within half the body width (0.5 m) of the segment from the
  robot to gamma_j: the straight line there would hit an obstacle.
* Q(s, a_j) = <phi_j, w>, phi_j = (V_j, p1_j, p2_j, zeta_j, 1); greedy over the feasible grid points.
* Training: fitted Q iteration (Ernst et al. 2005) with the linear architecture, on samples
  from episodes in one training world, reward -1e3 zeta_j - alpha1 V_j + max(500 alpha2, -5)
  (alpha1 = 200; alpha2 = +1 when the waypoint is at the goal, else -1).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InvalidArgument
from . import compiled

FEATURES = ("potential", "progress", "alignment", "zeta", "bias")
SIGMA_M = 0.5
ZETA_CLEARANCE_M = 0.5
ALPHA1 = 200.0
GOAL_REACHED_M = 0.5


def potential_map(grid: np.ndarray, points: np.ndarray, sigma: float = SIGMA_M) -> np.ndarray:
    """V in [0, 1]^N from the sensed points (robot frame)."""
    if len(points) == 0:
        return np.zeros(len(grid))
    from scipy.spatial import cKDTree

    d, _ = cKDTree(points).query(grid)   # nearest sensed point of every grid point
    return np.exp(-d * d / (2 * sigma * sigma))


def blocked(grid: np.ndarray, points: np.ndarray, clearance: float = ZETA_CLEARANCE_M) -> np.ndarray:
    """zeta_j: some sensed point within ``clearance`` of the segment [0, gamma_j]."""
    if len(points) == 0:
        return np.zeros(len(grid), dtype=bool)
    g2 = (grid * grid).sum(axis=1)
    t = np.clip(points @ grid.T / g2[None, :], 0.0, 1.0)  # (m, N) projection parameters
    dx = points[:, 0:1] - t * grid[None, :, 0]
    dy = points[:, 1:2] - t * grid[None, :, 1]
    return ((dx * dx + dy * dy) <= clearance * clearance).any(axis=0)


def features(grid: np.ndarray, points: np.ndarray, goal: np.ndarray, fov_radius: float) -> np.ndarray:
    """phi, shape (N, 5): (V_j, p1_j, p2_j, zeta_j, 1) for every grid point (robot frame inputs).

    The constant feature does not change the greedy choice; it lets the linear Q absorb the
    value baseline (the -5 per step), without which least squares bends the other weights.
    """
    if compiled.AVAILABLE and len(points):
        d, zeta = compiled.nearest_and_blocked(np.ascontiguousarray(grid, dtype=float),
                                                np.ascontiguousarray(points, dtype=float), ZETA_CLEARANCE_M)
        V = np.exp(-d * d / (2 * SIGMA_M * SIGMA_M))
    else:
        V, zeta = potential_map(grid, points), blocked(grid, points)
    gd = float(np.hypot(*goal))
    p1 = -np.hypot(*(goal - grid).T) / fov_radius
    p2 = (grid @ goal) / (np.hypot(*grid.T) * max(gd, 1e-12))
    return np.stack([V, p1, p2, zeta.astype(float), np.ones(len(grid))], axis=1)


def reward(phi: np.ndarray, at_goal: np.ndarray) -> np.ndarray:
    """The paper's reward for each action: -1e3 zeta - alpha1 V + max(500 alpha2, -5)."""
    return -1e3 * phi[:, 3] - ALPHA1 * phi[:, 0] + np.where(at_goal, 500.0, -5.0)


@dataclass(frozen=True)
class LinearPolicy:
    """Q(s, a_j) = <phi_j, w>; picks the feasible grid point of largest Q."""

    weights: np.ndarray
    provenance: dict

    def q_values(self, phi: np.ndarray) -> np.ndarray:
        return phi @ self.weights

    def choose(self, phi: np.ndarray, feasible: np.ndarray) -> int | None:
        """Index of the greedy waypoint among ``feasible`` (None when no grid point is feasible)."""
        if not feasible.any():
            return None
        q = np.where(feasible, self.q_values(phi), -np.inf)
        return int(np.argmax(q))

    def to_json(self) -> str:
        return json.dumps({"features": list(FEATURES), "weights": self.weights.tolist(),
                           "provenance": self.provenance}, indent=1)

    @classmethod
    def from_file(cls, path: str | Path) -> LinearPolicy:
        """Weights written by ``rawsafe train`` (JSON: features, weights, provenance)."""
        p = Path(path)
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except OSError as exc:
            raise InvalidArgument(str(p), f"cannot be read ({exc.strerror})") from None
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise InvalidArgument(str(p), "is not a JSON weights file (rawsafe train writes one)") from None
        if not isinstance(doc, dict) or doc.get("features") != list(FEATURES):
            got = doc.get("features") if isinstance(doc, dict) else doc
            raise InvalidArgument(f"{p}: features", f"must be {list(FEATURES)}, got {got!r}")
        w = doc.get("weights")
        if (not isinstance(w, list) or len(w) != len(FEATURES)
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in w)):
            raise InvalidArgument(f"{p}: weights", f"must be {len(FEATURES)} finite numbers, got {w!r}")
        return cls(np.array(w, dtype=float), doc.get("provenance", {}))


def shipped_weights_path() -> Path:
    return Path(str(resources.files("rawsafe") / "data" / "policy_weights.json"))


def shipped_policy() -> LinearPolicy:
    """The weights trained once in the training world and reused in every world (see provenance)."""
    return LinearPolicy.from_file(shipped_weights_path())


def fitted_q_iteration(samples: list[tuple[np.ndarray, float, np.ndarray | None]], w: np.ndarray, gamma: float,
                       iterations: int, ridge: float = 1e-3) -> np.ndarray:
    """Fitted Q iteration with the linear architecture: w <- argmin sum (phi.w - r - gamma max_a' Phi(s').w)^2.

    ``samples`` are (phi(s, a), r, Phi(s') or None at a terminal state).  Ridge-regularised
    least squares; stops early when w changes by less than 1e-9 (relative).
    """
    X = np.array([phi for phi, _, _ in samples])
    r = np.array([rew for _, rew, _ in samples])
    A = X.T @ X + ridge * np.eye(X.shape[1])
    for _ in range(iterations):
        nxt = np.array([0.0 if p is None else float(np.max(p @ w)) for _, _, p in samples])
        w_new = np.linalg.solve(A, X.T @ (r + gamma * nxt))
        if np.linalg.norm(w_new - w) <= 1e-9 * (1 + np.linalg.norm(w)):
            return w_new
        w = w_new
    return w
