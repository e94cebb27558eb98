"""One problem as every stage of a run sees it (``Scene``), and the run's time (``Budget``).

A ``Scene`` is the arm, the start and goal states and the obstacles, in their one shape (a
tuple of ``Obstacle``) with the safety margin they are grown by.  The collision checkers
that the stages ask (the map, the tree's edges, the screens, the verification) are built
once, on first use, and shared: a stage takes the scene, not the arm, the states and the
obstacles beside it.

A ``Budget`` is a run's time: when it started counting, its deadline (none: no deadline),
and whether it cut a step short.  A step asks it for the time left; nothing else carries
seconds, deadlines or clocks of its own.
"""

from __future__ import annotations

import math
import time
from functools import cached_property

import numpy as np

from .collision import SAFETY_MARGIN, as_obstacles


class Scene:
    """The arm, the start and goal states and the obstacles grown by ``margin`` [m].

    ``obstacles``: anything ``collision.as_obstacles`` takes (``Obstacle``, (x, y, r)
    triples, an (m, 3) array); kept as a tuple of ``Obstacle``.  The start and goal are
    float arrays (copies of what was given).
    """

    def __init__(self, arm, start, goal, obstacles=(), margin: float = SAFETY_MARGIN):
        self.arm = arm
        self.start = np.array(start, dtype=float)
        self.goal = np.array(goal, dtype=float)
        self.obstacles = tuple(as_obstacles(obstacles))
        self.margin = float(margin)

    def __repr__(self) -> str:
        return (f"Scene({self.arm.name}, {self.start.tolist()} -> {self.goal.tolist()}, "
                f"{len(self.obstacles)} obstacle(s), margin {self.margin:g} m)")

    @cached_property
    def checker(self):
        """The closed-form clearance to every obstacle grown by the margin
        (``FastCollisionChecker``), built once."""
        from .collision import FastCollisionChecker
        return FastCollisionChecker(self.arm, self.obstacles, self.margin)

    def check(self, segments, tolerance: float):
        """The verification of ``segments`` from the start (``steering.verify.check_segments``:
        the plant's re-simulation, its limits and the goal within ``tolerance``, the
        certified clearance to these obstacles)."""
        from .steering.verify import check_segments
        return check_segments(self.arm, self.start, self.goal, segments, tolerance,
                              obstacles=list(self.obstacles))


class Budget:
    """A run's time: counted from ``t0`` (``time.perf_counter()``; None: now) for
    ``seconds`` (None: no deadline).  ``cut``: whether the deadline ended a step."""

    def __init__(self, seconds: float | None = None, t0: float | None = None):
        self.t0 = time.perf_counter() if t0 is None else float(t0)
        self.seconds = None if seconds is None else float(seconds)
        self.end = None if seconds is None else self.t0 + self.seconds
        self.cut = False

    def __repr__(self) -> str:
        return "Budget(no deadline)" if self.end is None else \
            f"Budget({self.seconds:g} s, {self.left():.3f} s left)"

    def elapsed(self) -> float:
        """Seconds since the budget started counting."""
        return time.perf_counter() - self.t0

    def left(self) -> float:
        """Seconds to the deadline (inf: none; negative once it has passed)."""
        return math.inf if self.end is None else self.end - time.perf_counter()

    def passed(self) -> bool:
        """Whether the deadline has passed (and so cut the run short)."""
        if self.end is not None and time.perf_counter() >= self.end:
            self.cut = True
        return self.cut


__all__ = ["Budget", "Scene"]
