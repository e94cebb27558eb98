"""State samplers."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError


class BoxSampler:
    """Uniform in a hyper-rectangle; the goal with probability ``goal_bias`` while it is not in the tree."""

    def __init__(self, lower, upper, goal, goal_bias: float, rng: np.random.Generator):
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        if self.lower.shape != self.upper.shape or np.any(self.lower >= self.upper) \
                or not np.all(np.isfinite(self.lower)) or not np.all(np.isfinite(self.upper)):
            raise ParameterError("sampling region must be finite, with lower < upper in every "
                                 "dimension")
        if not 0.0 <= goal_bias <= 1.0:
            raise ParameterError("goal bias must lie in [0, 1]")
        self.goal = np.asarray(goal, dtype=float)
        self.goal_bias = float(goal_bias)
        self.rng = rng

    def contains(self, x) -> bool:
        x = np.asarray(x, dtype=float)
        return bool(np.all(x >= self.lower) and np.all(x <= self.upper))

    def sample_uniform(self, m: int) -> np.ndarray:
        """m uniform states, shape (m, dim)."""
        return self.rng.uniform(self.lower, self.upper, size=(m, self.lower.size))

    def sample(self, goal_in_tree: bool):
        """Returns (state, is_goal)."""
        if not goal_in_tree and self.rng.random() < self.goal_bias:
            return self.goal.copy(), True
        return self.rng.uniform(self.lower, self.upper), False
