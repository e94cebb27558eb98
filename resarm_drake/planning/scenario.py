"""One planning scenario: the problem (arm, start, goal, obstacles) and its planner configuration.

A ``Scenario`` is what every planning entry point passes around: the
CLI builds one from its flags and scene file, ``plan``
runs one, a run folder's ``settings.json`` is its JSON form (so ``--resume``
reads one back), and the studies' and benchmarks' Dask jobs are scenarios in
JSON form (``.jobs``).  It has one JSON form::

    {"version": 2,
     "problem": {"arm": "ra2", "start": [...], "goal": [...], "obstacles": [[x, y, r], ...]},
     "config": PlannerConfig.to_json()}

A scenario may leave ``start`` / ``goal`` / ``config`` open (None: the arm's
default); ``Scenario.resolved`` fills them in and checks the problem
against the arm (states, sampling region, obstacles), raising a
``ParameterError`` (or ``InvalidStateError``)
before any work.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from .presets import PlannerConfig, default_config

#: The arm file of a run on an arm of one's own, in its run folder.
ARM_FILE = "arm.yaml"
#: ``settings.json``: the file name in a run folder and its format version.
SETTINGS_FILE = "settings.json"
SETTINGS_VERSION = 2


def _state_tuple(x, what):
    if x is None:
        return None
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError):
        raise ParameterError(f"{what} must be numbers, got {x!r}") from None
    # real numbers in a flat list: booleans, complex values, strings and None are not states
    if raw.dtype.kind not in "iuf" or raw.ndim != 1:
        raise ParameterError(f"{what} must be a flat list of real numbers, got {x!r}")
    return tuple(float(v) for v in raw.astype(float))


@dataclass(frozen=True)
class Scenario:
    """A planning problem and the planner configuration that solves it (see the module docstring)."""

    arm: str
    start: tuple | None = None  # None: the arm's default start
    goal: tuple | None = None  # None: the arm's default goal
    obstacles: tuple = ()  # Obstacle, or (x, y, r) [m]
    config: PlannerConfig | None = None  # None: the arm's measured defaults

    def __post_init__(self):
        from ..collision import as_obstacles

        if not isinstance(self.arm, str):
            raise ParameterError(f"a scenario's arm is a name, got {self.arm!r}")
        object.__setattr__(self, "start", _state_tuple(self.start, "start state"))
        object.__setattr__(self, "goal", _state_tuple(self.goal, "goal state"))
        object.__setattr__(self, "obstacles", tuple(as_obstacles(self.obstacles)))
        if self.config is not None and not isinstance(self.config, PlannerConfig):
            raise ParameterError(f"config must be a PlannerConfig, got {type(self.config).__name__}")

    # ------------------------------------------------------------------ building
    def replace(self, **changes) -> Scenario:
        return dataclasses.replace(self, **changes)

    def with_settings(self, **changes) -> Scenario:
        """The same problem with configuration changes (PlannerConfig fields)."""
        return self.replace(config=(self.config or default_config(self.arm)).replace(**changes))

    def resolved(self, arm=None) -> Scenario:
        """This scenario with start, goal and configuration filled in, checked against the arm.

        ``arm``: the ArmModel of ``arm`` (loaded when not given).  Raises a
        ParameterError / InvalidStateError naming what is wrong.
        """
        from ..arms import load_arm
        from ..collision import endpoint_conflict
        from .metrics import ScaledEuclidean

        arm = load_arm(self.arm) if arm is None else arm
        if arm.name != self.arm:
            raise ParameterError(f"the scenario is for arm {self.arm}, not {arm.name}")
        config = self.config or default_config(arm.name)
        start = arm.default_start.copy() if self.start is None else \
            arm.check_state(self.start, "start state")
        goal = arm.default_goal.copy() if self.goal is None else \
            arm.check_state(self.goal, "goal state")
        from .runner import region_of
        region = region_of(arm, config)
        for what, x in (("start", start), ("goal", goal)):
            if np.any(x < region[0]) or np.any(x > region[1]):
                raise ParameterError(f"the {what} state {x.tolist()} lies outside the sampling "
                                     "region")
        if self.obstacles and arm.ndof != 2:
            raise ParameterError("obstacles apply to the two-dof arm (ra2)")
        if self.obstacles and (msg := endpoint_conflict(arm, self.obstacles, start, goal)):
            raise ParameterError(msg)
        tolerance = config.rrt_settings().goal_tolerance
        if ScaledEuclidean(arm.ndof, config.velocity_weight)(start[None, :], goal)[0] <= tolerance:
            raise ParameterError("the start and goal states are the same (within the planner's "
                                 f"goal tolerance {tolerance:g}): nothing to plan")
        return self.replace(start=start, goal=goal, config=config)

    def planner(self, arm=None, steer=None):
        """An RRT* on this scenario (resolved first): its sampler, metric, validity and settings.

        ``steer``: the steering (default: the planner steering of ``config.steering``,
        ``planner_steering``).  Polish is not the tree's
        business: ``plan`` adds it.
        """
        from ..arms import load_arm
        from .runner import build_planner, region_of

        arm = load_arm(self.arm) if arm is None else arm
        sc = self.resolved(arm)
        c = sc.config
        if steer is None:
            from ..steering import planner_steering
            steer = planner_steering(arm, c.steering)
        return build_planner(arm, steer, sc.start_array, sc.goal_array, c.rrt_settings(),
                             region_of(arm, c), c.velocity_weight, c.metric, list(sc.obstacles))

    # ------------------------------------------------------------------ reading
    def scene(self, arm):
        """The problem as the run's stages take it (``resarm_drake.scene.Scene``) on ``arm``
        (this scenario's model, loaded); resolved first where it leaves the start or the
        goal to the arm."""
        from ..scene import Scene
        sc = self if self.start is not None and self.goal is not None else self.resolved(arm)
        return Scene(arm, sc.start_array, sc.goal_array, sc.obstacles)

    @property
    def start_array(self) -> np.ndarray:
        return np.asarray(self.start, dtype=float)

    @property
    def goal_array(self) -> np.ndarray:
        return np.asarray(self.goal, dtype=float)

    # ------------------------------------------------------------------ JSON
    def problem_json(self) -> dict:
        """The problem part: arm, start, goal, obstacles (what a checkpoint belongs to)."""
        return {"arm": self.arm, "start": None if self.start is None else list(self.start),
                "goal": None if self.goal is None else list(self.goal),
                "obstacles": [[o.x, o.y, o.r] for o in self.obstacles]}

    def to_json(self) -> dict:
        config = self.config or default_config(self.arm)
        return {"version": SETTINGS_VERSION, "problem": self.problem_json(),
                "config": config.to_json()}

    @classmethod
    def from_json(cls, data) -> Scenario:
        """The scenario of ``to_json``'s form; ParameterError on anything else."""
        if not isinstance(data, dict):
            raise ParameterError(f"a scenario is a mapping, got {type(data).__name__}")
        if data.get("version") != SETTINGS_VERSION:
            raise ParameterError(f"settings format {data.get('version')!r}, this version reads "
                                 f"{SETTINGS_VERSION}")
        try:
            problem = data["problem"]
            unknown = set(problem) - {"arm", "start", "goal", "obstacles"}
            if unknown:
                raise ParameterError(f"unknown problem keys {', '.join(sorted(unknown))}")
            return cls(arm=problem["arm"], start=problem.get("start"), goal=problem.get("goal"),
                       obstacles=problem.get("obstacles") or (),
                       config=PlannerConfig.from_json(data["config"]))
        except (KeyError, TypeError, AttributeError) as exc:
            raise ParameterError(f"not a scenario ({type(exc).__name__}: {exc})") from None

    # ------------------------------------------------------------------ files
    def save(self, folder, extra: dict | None = None) -> Path:
        """Write ``settings.json`` (atomically) in ``folder``; ``extra`` keys are added."""
        from ..files import atomic_write_text, strict_json
        path = Path(folder) / SETTINGS_FILE
        atomic_write_text(path, strict_json({**self.to_json(), **(extra or {})}, indent=1))
        return path

    @staticmethod
    def save_arm(folder, model) -> Path | None:
        """An arm file's arm in ``folder`` (``ARM_FILE``), so that the run resumes on
        the arm it ran on wherever the original file went; None for a built-in arm.  A
        generated URDF is left out (it is generated again, the same); a URDF of one's own
        keeps its absolute path."""
        import yaml

        from ..arms.armfile import ARMS, arm_dict, generated_urdf_folder
        from ..files import atomic_write_text
        params = model.params
        # the built-in arms keep their own entries (an arm file may not take their names)
        if params.name in ("linear1", "ra1", "ra2") and params == ARMS[params.name]:
            return None
        data = arm_dict(params)
        if Path(data["urdf"]).parent == generated_urdf_folder():
            data.pop("urdf")
        path = Path(folder) / ARM_FILE
        atomic_write_text(path, yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
        return path

    @staticmethod
    def load_arm(folder, name: str):
        """The arm of a run folder: its saved arm file (``save_arm``), or the built-in
        arm ``name``."""
        from ..arms import load_arm
        path = Path(folder) / ARM_FILE
        return load_arm(str(path) if path.is_file() else name)

    @classmethod
    def load(cls, folder) -> Scenario:
        """The scenario of a run folder (its ``settings.json``); ParameterError naming the file."""
        path = Path(folder) / SETTINGS_FILE
        if not path.is_file():
            raise ParameterError(f"no {SETTINGS_FILE} in the run folder {folder}")
        try:
            return cls.from_json(json.loads(path.read_text()))
        except ParameterError as exc:
            raise ParameterError(f"{path}: {exc}") from None
        except (OSError, ValueError) as exc:
            raise ParameterError(f"{path} is not a settings file of this version "
                                 f"({type(exc).__name__}: {exc})") from None


__all__ = ["ARM_FILE", "SETTINGS_FILE", "SETTINGS_VERSION", "Scenario"]
