"""resarm_drake: time-optimal trajectories of the Resonating Arm on Drake.

Public API::

    import resarm_drake as rd
    arm = rd.load_arm("ra2")
    result = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    result.status, result.duration, result.segments       # SteerStatus, s, controls
    best = rd.optimal("ra2")                              # the same, verified on the plant
    best = rd.plan("ra2", obstacles=[(0.8, 0.0, 0.2)], time_budget=60)
    best.status, best.duration, best.trajectories()       # PlanStatus, s, Drake trajectories
    ref = rd.collocate(arm, arm.default_start, arm.default_goal)   # CollocationStatus in .status
    rd.animate(best, html="motion.html")                  # Meshcat, one self-contained file

Reference: M. Plooij-style Resonating Arm, MSc thesis (TU Delft, 2012),
"time-optimal trajectories with RRT*" (``shared/seed/thesis.txt``).
"""

import types as _types

from .errors import (
                     InvalidStateError,
                     ParameterError,
                     ResarmError,
                     ScreenshotError,
                     UnknownArmError,
                     UnknownSteeringError,
)

#: The rest of the public API, imported on first use (PEP 562): ``import resarm_drake`` loads
#: neither Drake (so that the ``resarm`` command records a signal during Drake's import,
#: ``resarm_drake._command``) nor a compiled steering, which a fresh install compiles in a
#: minute or more, until a run needs it; a separated scene's certificate needs none.
_WHERE = {"ArmModel": ".arms", "load_arm": ".arms", "animate": ".animation",
          "CollocationResult": ".collocation", "CollocationStatus": ".collocation",
          "collocate": ".collocation", "plan": ".api",
          "PlannerConfig": ".planning", "PlanResult": ".planning", "PlanStatus": ".planning",
          "Scenario": ".planning", "PolishStatus": ".polish",
          "SteerResult": ".steering", "SteerStatus": ".steering",
          "make_steering": ".steering", "optimal": ".optimal_motion",
          "OptimalResult": ".optimal_motion", "Scene": ".scene", "Budget": ".scene"}


from ._lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _WHERE, extra=("polish",))


class _Package(_types.ModuleType):
    """This package's module type: ``rd.polish`` is the function, even once the submodule
    of that name is imported (which binds the submodule to the package's attribute)."""

    @property
    def polish(self):
        from .polish import polish as function
        return function

    @polish.setter
    def polish(self, _submodule):  # the import system's binding: the function stays
        pass


import sys as _sys  # noqa: E402

_sys.modules[__name__].__class__ = _Package


__version__ = "0.1.0"

__all__ = ["ArmModel", "Budget", "CollocationResult", "CollocationStatus", "InvalidStateError",
           "OptimalResult", "ParameterError", "PlanResult", "PlanStatus", "PlannerConfig", "PolishStatus",
           "ResarmError", "Scenario", "Scene", "ScreenshotError", "SteerResult", "SteerStatus", "UnknownArmError",
           "UnknownSteeringError", "animate", "collocate", "load_arm", "make_steering", "optimal",
           "plan", "polish"]
