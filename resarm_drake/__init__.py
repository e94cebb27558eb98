"""resarm_drake: time-optimal trajectories of the Resonating Arm on Drake.

Public API::

    import resarm_drake as rd
    arm = rd.load_arm("ra2")
    result = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    result.status, result.duration, result.segments       # SteerStatus, s, controls
    best = rd.plan("ra2", obstacles=[(0.8, 0.0, 0.2)], time_budget=60)
    best.status, best.duration, best.trajectories()       # PlanStatus, s, Drake trajectories
    ref = rd.collocate(arm, arm.default_start, arm.default_goal)   # CollocationStatus in .status
    rd.animate(best, html="motion.html")                  # Meshcat, one self-contained file

Reference: M. Plooij-style Resonating Arm, MSc thesis (TU Delft, 2012),
"time-optimal trajectories with RRT*" (``shared/seed/thesis.txt``).
"""

from . import _early_signals  # noqa: F401  (first: a signal during the import is recorded)
from .arms import ArmModel, load_arm
from .errors import (
                     InvalidStateError,
                     ParameterError,
                     ResarmError,
                     ScreenshotError,
                     UnknownArmError,
                     UnknownSteeringError,
)
from .animation import animate
from .collocation import CollocationResult, CollocationStatus, collocate
from .api import plan
from .planning import PlannerConfig, PlanResult, PlanStatus, Scenario
from .polish import PolishStatus, polish
from .steering import SteerResult, SteerStatus, make_steering

__version__ = "0.1.0"

__all__ = ["ArmModel", "CollocationResult", "CollocationStatus", "InvalidStateError",
           "ParameterError", "PlanResult", "PlanStatus", "PlannerConfig", "PolishStatus",
           "ResarmError", "Scenario", "ScreenshotError", "SteerResult", "SteerStatus", "UnknownArmError",
           "UnknownSteeringError", "animate", "collocate", "load_arm", "make_steering", "plan",
           "polish"]
