"""Validity of edges: joint limits along the whole edge (obstacles come later)."""

from __future__ import annotations

import numpy as np


class JointLimitValidity:
    """An edge is valid when every sampled state and the extrema lie within the joint limits."""

    needs_states = False  # the extrema suffice (the planner may pass no states)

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


class ObstacleValidity(JointLimitValidity):
    """Joint limits plus no collision with the obstacles at any sampled state of the edge.

    The steering's states are at most 1 ms apart (its RK4 steps and friction
    events); the 0.05 m safety margin of thesis 6.4.4 covers the motion between
    samples (the tip moves at most 0.8 m x 30 rad/s x 1 ms = 2.4 cm).
    The check is the closed form of ``FastCollisionChecker``
    (tested equal to Drake's SceneGraph queries).
    """

    needs_states = True

    def __init__(self, arm, obstacles, margin=None, tol: float = 1e-9):
        from ..collision import SAFETY_MARGIN, FastCollisionChecker
        super().__init__(arm.joint_lower, arm.joint_upper, tol)
        self.checker = FastCollisionChecker(arm, obstacles,
                                            SAFETY_MARGIN if margin is None else margin)
        self.obstacles = self.checker.obstacles

    def edge_valid(self, states, q_min=None, q_max=None) -> bool:
        if not super().edge_valid(states, q_min, q_max):
            return False
        return self.checker.states_free(states)
