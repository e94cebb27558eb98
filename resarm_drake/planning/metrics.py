"""Distance metrics in state space (thesis eq. 4.28)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, require_number


class ScaledEuclidean:
    """sqrt(sum dtheta^2 + (w * domega)^2), the thesis's scaled Euclidean metric."""

    def __init__(self, ndof: int, velocity_weight: float = 0.1):
        velocity_weight = require_number("velocity weight", velocity_weight, 0.0, lo_open=True)
        self.weights = np.concatenate([np.ones(ndof), np.full(ndof, float(velocity_weight))])

    def __call__(self, X, x):
        """Distances from each row of X (m, 2n) to x (2n,)."""
        d = (np.asarray(X) - np.asarray(x)) * self.weights
        return np.sqrt(np.einsum("ij,ij->i", d, d))


def _wrong_side(X, x, ndof):
    """Per dof, True where a vertex lies on the wrong side of the target (thesis 6.8.2).

    To reach a target moving with omega > 0 from a vertex without a back-and-
    forth motion, the vertex must lie at a smaller angle (to its left in the
    theta-omega plane); with omega < 0 at a larger one; with omega = 0 any
    side will do.
    """
    dth = X[:, :ndof] - x[:ndof]
    w = x[ndof:]
    return ((w > 0) & (dth > 0)) | ((w < 0) & (dth < 0))


class SimplePenalty(ScaledEuclidean):
    """Scaled Euclidean distance, vertices on the wrong side of the target dropped (distance inf)."""

    def __init__(self, ndof: int, velocity_weight: float = 0.1):
        super().__init__(ndof, velocity_weight)
        self.ndof = ndof

    def __call__(self, X, x):
        X = np.asarray(X, dtype=float)
        x = np.asarray(x, dtype=float)
        d = super().__call__(X, x)
        return np.where(_wrong_side(X, x, self.ndof).any(axis=1), np.inf, d)


class ComplexPenalty(ScaledEuclidean):
    """Scaled Euclidean distance times a penalty for vertices on the wrong side (thesis Fig. 6.18).

    Our reading of 6.8.2 (the thesis gives no formula): for each dof on the
    wrong side, an angle factor ``1 + (a_max - 1) * alpha / (pi / 2)`` with
    alpha the angle between the vertical line through the target and the
    line from the target to the vertex in that dof's (theta, w * omega) plane,
    times a speed factor ``1 + (w_max - 1) * min(1, |d omega| / omega_max)``;
    the penalties of the dofs multiply.  Vertices on the right side keep the
    plain distance.
    """

    def __init__(self, ndof: int, velocity_weight: float = 0.1, angle_max: float = 1.5,
                 speed_max: float = 1.5, omega_max=None):
        super().__init__(ndof, velocity_weight)
        angle_max = require_number("angle penalty factor", angle_max, 1.0)
        speed_max = require_number("speed penalty factor", speed_max, 1.0)
        self.ndof = ndof
        self.angle_max, self.speed_max = float(angle_max), float(speed_max)
        self.omega_max = np.full(ndof, 20.0) if omega_max is None else np.asarray(omega_max, float)

    def __call__(self, X, x):
        X = np.asarray(X, dtype=float)
        x = np.asarray(x, dtype=float)
        d = super().__call__(X, x)
        n = self.ndof
        wrong = _wrong_side(X, x, n)
        dth = np.abs(X[:, :n] - x[:n])
        dw = np.abs(X[:, n:] - x[n:])
        alpha = np.arctan2(dth, self.weights[n:] * dw)  # 0 on the vertical line, pi/2 level
        pen = (1 + (self.angle_max - 1) * alpha / (np.pi / 2)) * \
            (1 + (self.speed_max - 1) * np.minimum(1.0, dw / self.omega_max))
        return d * np.prod(np.where(wrong, pen, 1.0), axis=1)


METRICS = ("euclidean", "simple-penalty", "complex-penalty")


def make_metric(name: str, ndof: int, velocity_weight: float = 0.1, factors=(1.5, 1.5),
                omega_max=None):
    """The metric ``name`` of ``METRICS``."""
    if name == "euclidean":
        return ScaledEuclidean(ndof, velocity_weight)
    if name == "simple-penalty":
        return SimplePenalty(ndof, velocity_weight)
    if name == "complex-penalty":
        return ComplexPenalty(ndof, velocity_weight, factors[0], factors[1], omega_max)
    raise ParameterError(f"unknown metric {name!r}; choose one of {', '.join(METRICS)}")
