"""Typed steering results (status, duration, control segments, sampled states)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from ..controls import Controls, WithControls


class SteerStatus(str, enum.Enum):
    """Outcome of one steering call."""

    SUCCESS = "success"  # the goal is reached within tolerance, limits respected
    #: no motion exists: a proof comes with it (``info["certificate"]``), or the steering
    #: is exact (the analytic steering of the linear arm enumerates every optimal structure)
    INFEASIBLE = "infeasible"
    #: nothing reached the goal within the limits, and nothing proved that nothing can
    #: (``info["candidates"]`` says what was tried)
    NO_SOLUTION = "no_solution"
    SOLVER_FAILURE = "solver_failure"  # the optimizer failed on every candidate


@dataclass
class SteerResult(WithControls):
    """One steering answer: ``x_from`` -> ``x_to`` under piecewise-constant torques.

    Attributes
    ----------
    status : SteerStatus
    duration : float
        Total time [s]; ``nan`` unless ``status`` is SUCCESS.
    segments : list of (ndarray, float)
        ``(torque vector [Nm], duration [s])`` in order from the start.
    times : ndarray (k,)
        Sample times [s] of ``states``.
    states : ndarray (k, 2n)
        States along the trajectory (from the steering's own integrator).
    final_state : ndarray (2n,)
        End state reached by the segments (not the requested goal).
    goal_error : float
        Scaled distance from ``final_state`` to the goal (see the steering's
        ``goal_tolerance``).
    x_from, x_to : ndarray (2n,)
    info : dict
        Steering-specific details: the candidates tried, the switch states,
        model errors of approximate steering, solver statuses, wall time.
    """

    status: SteerStatus
    duration: float
    segments: list
    times: np.ndarray
    states: np.ndarray
    final_state: np.ndarray
    goal_error: float
    x_from: np.ndarray
    x_to: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status is SteerStatus.SUCCESS

    @property
    def controls(self) -> Controls:
        """The segments as one ``Controls``."""
        return Controls.from_segments(self.segments)


    @staticmethod
    def failure(status: SteerStatus, x_from, x_to, **info) -> SteerResult:
        """A result with no trajectory."""
        x_from = np.asarray(x_from, dtype=float)
        nan = np.full_like(x_from, np.nan)
        return SteerResult(status, float("nan"), [], np.zeros(0), np.zeros((0, x_from.size)),
                           nan, float("inf"), x_from, np.asarray(x_to, dtype=float), dict(info))

    def segments_json(self) -> list:
        """Segments in the controls' JSON form ``[{"torque": [...], "duration": s}, ...]``."""
        return self.controls.to_json()
