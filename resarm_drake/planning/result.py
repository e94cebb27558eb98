"""What :func:`resarm_drake.plan` returns: the JSON answer with typed access.

A :class:`PlanResult` *is* the JSON object that ``resarm plan --json`` prints
(a ``dict``: every key, strings and lists, so it dumps and compares as it
always did), with typed properties on top: the status as a
:class:`PlanStatus`, the controls as ``(torque array, duration)`` pairs, the
states as arrays, the obstacles as :class:`~resarm_drake.collision.Obstacle`,
and the trajectory as Drake ``PiecewisePolynomial`` s from the re-simulation.
"""

from __future__ import annotations

from enum import Enum

import numpy as np


class PlanStatus(str, Enum):
    """Outcome of a planning run (the ``status`` key)."""

    SUCCESS = "success"  # a path reaches the goal (see ``verified`` for the re-simulation)
    NO_SOLUTION = "no_solution"  # no path within the budget
    INFEASIBLE = "infeasible"  # no motion exists (the ``certificate`` key holds the proof)


class PlanResult(dict):
    """The answer of :func:`resarm_drake.plan` (see the module docstring)."""

    @property
    def status(self) -> PlanStatus:
        return PlanStatus(self["status"])

    @property
    def success(self) -> bool:
        """A path exists and survived the independent re-simulation (and Drake's geometry)."""
        return self.status is PlanStatus.SUCCESS and bool(self.get("verified"))

    @property
    def duration(self) -> float | None:
        return self.get("duration")

    @property
    def verified(self) -> bool:
        return bool(self.get("verified"))

    @property
    def interrupted(self) -> bool:
        return bool(self.get("interrupted"))

    @property
    def arm(self) -> str:
        return self["arm"]

    @property
    def start(self) -> np.ndarray:
        return np.asarray(self["start"], dtype=float)

    @property
    def goal(self) -> np.ndarray:
        return np.asarray(self["goal"], dtype=float)

    @property
    def obstacles(self) -> list:
        from ..collision import Obstacle
        return [Obstacle(*o) for o in self.get("obstacles") or []]

    @property
    def segments(self):
        """The reported path's controls (a :class:`~resarm_drake.controls.Controls`; empty
        without a path)."""
        from ..controls import Controls
        raw = self.get("segments") or []
        return Controls.from_json(raw, len(raw[0]["torque"])) if raw else Controls.from_segments([])

    def trajectories(self, arm=None):
        """(states, torques) as Drake ``PiecewisePolynomial`` s, from the re-simulation."""
        from ..arms import load_arm
        from ..export import trajectories
        return trajectories(arm if arm is not None else load_arm(self.arm), self.start,
                            self.segments)

    def animate(self, **kw):
        """The reported path in Meshcat (:func:`resarm_drake.animation.animate`)."""
        from ..animation import animate
        return animate(self, **kw)

    def to_json(self, indent=None) -> str:
        """Strict JSON (a non-finite number becomes null), as ``resarm plan --json``."""
        from ..files import strict_json
        return strict_json(dict(self), indent=indent)


__all__ = ["PlanResult", "PlanStatus"]
