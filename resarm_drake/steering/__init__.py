"""Steering functions: ``steer(x_from, x_to) -> SteerResult``.

Names (``make_steering(arm, name)``):

* ``"analytic"`` - exact one-switch bang-bang of the linear arm (thesis 4.3).
* ``"approx-analytic"`` - constant spring+friction torque approximation for
  the one-dof Resonating Arm (thesis 5.4).
* ``"bang-bang"`` - numerical bang-bang, one Drake MathematicalProgram per
  switching sequence, solved by SNOPT: one switch for the one-dof arms
  (thesis 5.5), three switches over 32 candidates for ``ra2`` (thesis 6.3).
"""

from __future__ import annotations

from ..errors import ParameterError, UnknownSteeringError
from .analytic import AnalyticSteering, ApproxAnalyticSteering
from .bang_bang_one_dof import BangBangSteering
from .bang_bang_two_dof import BangBang2Steering
from .common import GOAL_TOLERANCE, goal_distance
from .result import SteerResult, SteerStatus


def bang_bang(arm, **options):
    """Numerical bang-bang steering for ``arm``: one switch (one dof) or three (two dof)."""
    if arm.ndof == 2:
        return BangBang2Steering(arm, **options)
    return BangBangSteering(arm, **options)


STEERINGS = {
    "analytic": AnalyticSteering,
    "approx-analytic": ApproxAnalyticSteering,
    "bang-bang": bang_bang,
}

#: Which steering each arm uses when none is named.
DEFAULT_STEERING = {"linear1": "analytic", "ra1": "bang-bang", "ra2": "bang-bang"}


def default_steering(arm) -> str:
    """The arm's usual steering: ``DEFAULT_STEERING`` for the built-in arms, the
    numerical bang-bang steering for an arm file's (the analytic one needs the linear arm)."""
    return DEFAULT_STEERING.get(arm.name, "bang-bang")


def steering_names_for(arm) -> list[str]:
    """The steering names that apply to ``arm``."""
    names = []
    for name, cls in STEERINGS.items():
        try:
            cls(arm)
        except ParameterError:
            continue
        names.append(name)
    return names


def _model(arm):
    """An ArmModel from a model, an arm's name or an arm file's path."""
    from ..arms import ArmModel, load_arm
    return arm if isinstance(arm, ArmModel) else load_arm(arm)


def make_steering(arm, name: str | None = None, **options):
    """Build the steering function ``name`` for ``arm`` (an ``ArmModel``, an arm's
    name or an arm file's path).

    ``name`` defaults to the arm's usual steering (``DEFAULT_STEERING``).
    Raises ``UnknownSteeringError`` for an unknown name or one that does
    not apply to this arm, and ``ParameterError`` for an option out of its range.
    """
    arm = _model(arm)
    if name is None:
        name = default_steering(arm)
    if not isinstance(name, str) or name not in STEERINGS:
        raise UnknownSteeringError(
            f"unknown steering {name!r}; choose one of {', '.join(STEERINGS)}")
    try:
        return STEERINGS[name](arm, **options)
    except ParameterError as exc:
        if options and name in steering_names_for(arm):
            raise  # the steering applies to the arm; an option is out of its range
        raise UnknownSteeringError(f"steering {name!r} does not apply to arm {arm.name}: {exc}") from None


#: The two-dof bang-bang steering inside a planner.  Most of a planner's connection
#: attempts have no answer, and each fallback would make every one of them slower: no
#: multi-start fallback, no SNOPT fallback, and no second screen guess from the time
#: bound (ra2 at 60 s: 2.0-2.2 iterations/s with the second guess, 3.2-4.0 without it, the
#: same best paths; measured before issue 12's speed-ups).
PLANNER_OPTIONS = {"fallback_starts": 0, "bound_guess": False, "fallback_snopt": False,
                   "long_guess": 0.0}


def planner_steering(arm, name: str | None = None, **options):
    """``make_steering`` as a planner uses it: for the two-dof bang-bang steering with
    ``PLANNER_OPTIONS`` (``options`` override them)."""
    if arm.ndof == 2 and (name or default_steering(arm)) == "bang-bang":
        options = {**PLANNER_OPTIONS, **options}
    return make_steering(arm, name, **options)


__all__ = [
    "DEFAULT_STEERING",
    "GOAL_TOLERANCE",
    "PLANNER_OPTIONS",
    "STEERINGS",
    "BangBang2Steering",
    "BangBangSteering",
    "SteerResult",
    "SteerStatus",
    "goal_distance",
    "make_steering",
    "planner_steering",
    "steering_names_for",
]
