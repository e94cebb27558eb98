"""What ``resarm_drake.plan`` returns: a ``PlanResult``.

A dataclass: the answer's main parts as typed fields (the status as a
``PlanStatus``, the controls as ``Controls``, the
states as arrays, the obstacles as ``Obstacle``; the path's class, its source, the
configuration-space map, the timeline and the tree's own path as ``motion_class``,
``source``, ``cspace``, ``timeline`` and ``planned``) and everything else of the answer in
``details``.  ``PlanResult.to_json`` gives the
JSON object that ``resarm plan --json`` prints; the result also reads as that
object (``result["duration"]``, ``result.get("classes")``), and
``PlanResult.trajectories`` gives Drake ``PiecewisePolynomial`` s from the
re-simulation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum

import numpy as np


class PlanStatus(str, Enum):
    """Outcome of a planning run (the ``status`` key)."""

    SUCCESS = "success"  # a path reaches the goal (see ``verified`` for the re-simulation)
    NO_SOLUTION = "no_solution"  # no path within the budget
    INFEASIBLE = "infeasible"  # no motion exists (the ``certificate`` key holds the proof)


#: The JSON keys that are typed fields of ``PlanResult`` (the rest is ``details``).
_FIELDS = ("arm", "start", "goal", "obstacles", "status", "duration", "verified",
           "interrupted", "segments")
#: JSON keys held as typed fields of other names (``class`` is a Python keyword).
_RENAMED = {"class": "motion_class", "source": "source", "cspace": "cspace",
            "timeline": "timeline", "planned": "planned"}


@dataclass(eq=False)
class PlanResult(Mapping):
    """The answer of ``resarm_drake.plan`` (see the module docstring)."""

    arm: str
    start: np.ndarray
    goal: np.ndarray
    obstacles: list
    status: PlanStatus
    duration: float | None
    verified: bool
    interrupted: bool
    segments: object  # Controls of the reported path (empty without a path)
    details: dict = field(default_factory=dict)  # the rest of the JSON answer
    #: the homotopy class of the reported path (e.g. ``"push (0.8,0):+"``; JSON key ``class``)
    motion_class: str | None = None
    #: where the reported path came from (the tree, a polish, a route's collocation seed)
    source: str | None = None
    #: the configuration-space map of a scene with obstacles: grid, routes, certificate
    cspace: dict | None = None
    #: [wall time [s], duration [s], source] of each improvement of the best path (around
    #: obstacles)
    timeline: list | None = None
    #: the tree's own best path, as planned (its duration and verification)
    planned: dict | None = None

    @classmethod
    def from_json(cls, data: dict) -> "PlanResult":
        """From the JSON object of ``resarm plan --json`` (or a ``result.json``)."""
        from ..collision import Obstacle
        from ..controls import Controls
        raw = data.get("segments") or []
        segments = (Controls.from_json(raw, len(raw[0]["torque"])) if raw
                    else Controls.from_segments([]))
        return cls(arm=data["arm"], start=np.asarray(data["start"], dtype=float),
                   goal=np.asarray(data["goal"], dtype=float),
                   obstacles=[Obstacle(*o) for o in data.get("obstacles") or []],
                   status=PlanStatus(data["status"]), duration=data.get("duration"),
                   verified=bool(data.get("verified")),
                   interrupted=bool(data.get("interrupted")), segments=segments,
                   details={k: v for k, v in data.items()
                            if k not in _FIELDS and k not in _RENAMED},
                   motion_class=data.get("class"), source=data.get("source"),
                   cspace=data.get("cspace"), timeline=data.get("timeline"),
                   planned=data.get("planned"))

    def to_json(self) -> dict:
        """The JSON object of ``resarm plan --json``, key for key (a new dict)."""
        head = {"arm": self.arm, "start": self.start.tolist(), "goal": self.goal.tolist(),
                "obstacles": [[o.x, o.y, o.r] for o in self.obstacles]}
        out = dict(head)
        out.update(self.details)
        out.update({key: getattr(self, name) for key, name in _RENAMED.items()
                    if getattr(self, name) is not None})  # None: the answer has no such part
        out.update(status=self.status.value, duration=self.duration, verified=self.verified,
                   interrupted=self.interrupted, segments=self.segments.to_json())
        return out

    def dumps(self, indent=None) -> str:
        """Strict JSON (a non-finite number becomes null), as ``resarm plan --json``."""
        from ..files import strict_json
        return strict_json(self.to_json(), indent=indent)

    # the JSON object's keys, read-only: a typed field's own value, or the detail's
    def __getitem__(self, key):
        if key in _RENAMED:
            value = getattr(self, _RENAMED[key])
            if value is None:
                raise KeyError(key)
            return value
        if key in self.details:
            return self.details[key]
        if key in _FIELDS:
            return self.to_json()[key]
        raise KeyError(key)

    def __iter__(self):
        return iter(self.to_json())

    def __len__(self):
        return len(self.to_json())

    @property
    def success(self) -> bool:
        """A path exists and survived the independent re-simulation (and Drake's geometry)."""
        return self.status is PlanStatus.SUCCESS and self.verified

    def trajectories(self, arm=None):
        """(states, torques) as Drake ``PiecewisePolynomial`` s, from the re-simulation."""
        from ..arms import load_arm
        from ..export import trajectories
        return trajectories(arm if arm is not None else load_arm(self.arm), self.start,
                            self.segments)


__all__ = ["PlanResult", "PlanStatus"]
