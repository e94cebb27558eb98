"""What the planner needs of its parts: the declared interfaces (``typing.Protocol``).

``RRTStar`` sees its steering, metric,
sampler and validity check only through these.  Each attribute and method
below is read by the planner; none is looked up with a fallback, so a part
that lacks one is refused when the planner is built (``check_parts``)
rather than failing deep inside a run.  The house's implementations:

* steering: ``SteeringBase`` and its
  subclasses (the no-op batching of the base class; the two-dof bang-bang
  steering screens a rewire's targets in one call);
* metric: ``resarm_drake.planning.metrics``;
* sampler: ``BoxSampler``;
* validity: ``resarm_drake.planning.validity``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import ParameterError


@runtime_checkable
class Steering(Protocol):
    """``steer(x_from, x_to[, max_duration]) -> SteerResult`` and what the planner asks of it."""

    #: An edge ends exactly on its target (analytic steering) or within ``goal_tolerance``.
    exact_connections: bool
    #: ``__call__`` takes ``max_duration`` and may give up on slower trajectories.
    accepts_budget: bool
    goal_tolerance: float

    def __call__(self, x_from, x_to, max_duration=None): ...

    def time_lower_bound(self, x_from, X_to) -> np.ndarray:
        """Admissible bound on the steering time from ``x_from`` to each row of ``X_to``."""

    def estimate(self, x_from, x_to) -> float:
        """A cheap estimate of the steering time (``estimate_margin`` pruning)."""

    def propagate(self, x_from, torques, durations, with_states: bool = False):
        """Re-apply an edge's controls from another start: (end, q_min, q_max[, states])."""

    def prescreen(self, x_from, X_to, max_durations=None) -> int:
        """Prepare several calls from ``x_from`` at once (batched rewiring); 0 if it does not."""

    def clear_prescreen(self) -> None:
        """Forget what ``prescreen`` prepared and no call used."""


@runtime_checkable
class Metric(Protocol):
    """``metric(X, x) -> distances`` from every row of X to x."""

    def __call__(self, X, x) -> np.ndarray: ...


@runtime_checkable
class Sampler(Protocol):
    """Random states in the sampling region, with its bounds and random generator."""

    lower: np.ndarray
    upper: np.ndarray
    rng: np.random.Generator

    def sample(self, goal_in_tree: bool):
        """(state, is_goal)."""

    def sample_uniform(self, m: int) -> np.ndarray:
        """m uniform states, shape (m, dim)."""

    def contains(self, x) -> bool: ...


@runtime_checkable
class Validity(Protocol):
    """Whether an edge (its sampled states and joint extrema) may enter the tree."""

    #: The check needs the edge's states (obstacles), not only its joint extrema.
    needs_states: bool

    def edge_valid(self, states, q_min=None, q_max=None) -> bool: ...


def _members(proto) -> list[str]:
    """The attributes and methods a protocol declares."""
    names = set(getattr(proto, "__annotations__", {}))
    names.update(n for n, v in vars(proto).items()
                 if callable(v) and (not n.startswith("_") or n == "__call__"))
    return sorted(names)


def check_parts(steer, metric, sampler, validity) -> None:
    """Raise ``ParameterError`` naming the first part that does
    not provide its interface (and what it lacks)."""
    for label, part, proto in (("steering", steer, Steering), ("metric", metric, Metric),
                               ("sampler", sampler, Sampler), ("validity", validity, Validity)):
        if not isinstance(part, proto):
            names = [n for n in _members(proto) if not hasattr(part, n)]
            raise ParameterError(f"the planner's {label} {type(part).__name__} does not provide "
                                 f"the {proto.__name__} interface"
                                 + (f" (missing: {', '.join(names)})" if names else ""))


__all__ = ["Metric", "Sampler", "Steering", "Validity", "check_parts"]
