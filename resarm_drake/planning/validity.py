"""Validity of edges: joint limits along the whole edge (obstacles come later)."""

from __future__ import annotations

import numpy as np


class JointLimitValidity:
    """An edge is valid when every sampled state and the extrema lie within the joint limits."""

    def __init__(self, lower, upper, tol: float = 1e-9):
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.tol = tol

    def edge_valid(self, states, q_min=None, q_max=None) -> bool:
        n = self.lower.size
        q = np.asarray(states)[:, :n] if len(states) else np.zeros((0, n))
        lo = q.min(axis=0) if q.size else np.full(n, np.inf)
        hi = q.max(axis=0) if q.size else np.full(n, -np.inf)
        if q_min is not None:
            lo = np.minimum(lo, q_min)
            hi = np.maximum(hi, q_max)
        return bool(np.all(lo >= self.lower - self.tol) and np.all(hi <= self.upper + self.tol))
