"""State samplers: the box, informed and path-biased samplers of the planner."""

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


class MapSampler(BoxSampler):
    """A ``BoxSampler`` that draws only states whose configuration may be free in a
    configuration-space map (``CSpaceMap``): a state in
    a surely blocked cell can lie on no path, so drawing it only costs a steering call."""

    #: Batches drawn before giving up on a free state (the box's own state then).
    TRIES = 64

    def __init__(self, lower, upper, goal, goal_bias: float, rng: np.random.Generator, cspace):
        super().__init__(lower, upper, goal, goal_bias, rng)
        self.cspace = cspace

    def sample_uniform(self, m: int) -> np.ndarray:
        out = np.empty((0, self.lower.size))
        for _ in range(self.TRIES):
            X = super().sample_uniform(max(m, 16))
            out = np.vstack([out, X[self.cspace.may_be_free(X)]])
            if len(out) >= m:
                return out[:m]
        return np.vstack([out, super().sample_uniform(m - len(out))])

    def sample(self, goal_in_tree: bool):
        if not goal_in_tree and self.rng.random() < self.goal_bias:
            return self.goal.copy(), True
        return self.sample_uniform(1)[0], False


class InformedSampler:
    """Uniform states of a box whose admissible cost bound start -> x -> goal lies below a
    given cost (informed RRT*, Gammell et al. 2014).

    ``bound(x, X)`` is an admissible bound on the cost from x to each row of X (the
    steering's ``time_lower_bound``).  Only states that cannot lie on a path cheaper than
    the cost are removed, so the optimum stays reachable.  Draws batches of ``batch``
    uniform states, at most ``tries`` of them.
    """

    def __init__(self, box: BoxSampler, bound, start, goal, batch: int = 128, tries: int = 64):
        self.box, self.bound = box, bound
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.batch, self.tries = int(batch), int(tries)

    def sample(self, best: float):
        """The first uniform state whose bound is below ``best``; None after ``tries`` batches."""
        for _ in range(self.tries):
            X = self.box.sample_uniform(self.batch)
            bound = self.bound(self.start, X) + self.bound(X, self.goal)
            ok = np.flatnonzero(bound < best)
            if ok.size:
                return X[ok[0]]
        return None


class PathBiasedSampler:
    """States near given path states (path-biased sampling, beyond the thesis).

    A path state, moved by Gaussian noise whose scale is drawn log-uniformly from
    ``NOISE`` times the box's width, redrawn until it lies in the box (a uniform
    state of the box after 20 tries).  A planner draws only a share of its samples
    here, so every part of the region keeps being sampled.  Uses the box's generator.
    """

    #: Noise scales, as shares of the box's width (a scale-free local search).
    NOISE = (1e-4, 0.1)

    def __init__(self, box: BoxSampler):
        self.box = box

    def sample(self, states) -> np.ndarray:
        lo, hi, rng = self.box.lower, self.box.upper, self.box.rng
        a, b = np.log10(self.NOISE[0]), np.log10(self.NOISE[1])
        for _ in range(20):
            x = states[rng.integers(len(states))]
            x = x + rng.normal(size=x.size) * 10 ** rng.uniform(a, b) * (hi - lo)
            if np.all(x >= lo) and np.all(x <= hi):
                return x
        return self.box.sample_uniform(1)[0]
