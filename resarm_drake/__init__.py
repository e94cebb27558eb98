"""resarm_drake: time-optimal trajectories of the Resonating Arm on Drake.

Public API::

    from resarm_drake import load_arm, make_steering
    arm = load_arm("ra1")
    steer = make_steering(arm, "bang-bang")
    result = steer([-0.88, 0.0], [0.88, 0.0])
    result.status, result.duration, result.segments

Reference: M. Plooij-style Resonating Arm, MSc thesis (TU Delft, 2012),
"time-optimal trajectories with RRT*" (``shared/seed/thesis.txt``).
"""

from .arms import ArmModel, load_arm
from .errors import (
                     InvalidStateError,
                     ParameterError,
                     ResarmError,
                     UnknownArmError,
                     UnknownSteeringError,
)
from .planning import PlannerConfig, plan
from .polish import polish
from .steering import SteerResult, SteerStatus, make_steering

__version__ = "0.1.0"

__all__ = ["ArmModel", "InvalidStateError", "ParameterError", "ResarmError", "SteerResult",
           "SteerStatus", "UnknownArmError", "UnknownSteeringError", "load_arm",
           "make_steering", "PlannerConfig", "plan", "polish"]
