"""Distance metrics in state space (thesis eq. 4.28)."""

from __future__ import annotations

import numpy as np


class ScaledEuclidean:
    """sqrt(sum dtheta^2 + (w * domega)^2), the thesis's scaled Euclidean metric."""

    def __init__(self, ndof: int, velocity_weight: float = 0.1):
        if velocity_weight <= 0:
            raise ValueError("velocity weight must be > 0")
        self.weights = np.concatenate([np.ones(ndof), np.full(ndof, float(velocity_weight))])

    def __call__(self, X, x):
        """Distances from each row of X (m, 2n) to x (2n,)."""
        d = (np.asarray(X) - np.asarray(x)) * self.weights
        return np.sqrt(np.einsum("ij,ij->i", d, d))
