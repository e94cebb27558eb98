"""Planner configurations: the measured defaults per arm and the thesis's settings as presets.

A ``PlannerConfig`` is every setting of one ``resarm plan`` run that is
not the problem itself (arm, start, goal, obstacles): steering, budget, RRT*
settings, metric, sampling region and whether the best path is polished.
It has one JSON form (``to_json`` / ``from_json``), the one that
``resarm plan --show-settings`` prints and every result records.

* ``default_config`` gives, per arm, the settings that measured best
  here (``README.md``, "Planning defaults"; ``studies/bench_defaults.py``).
* ``PRESETS`` are the thesis's settings tables, each exactly the table
  of its section (thesis 4.4, 5.5, 6.5, 6.6 and runs c / d of 6.9).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, require_number

#: Largest velocity weight of the metric (the thesis uses 0.1 and 0.01) and largest
#: |bound| of a sampling region [rad, rad/s]; beyond these a value is a typo.
MAX_VELOCITY_WEIGHT = 1e3
MAX_REGION = 1e3

#: Sampling regions [q1, q2, w1, w2] lower / upper of thesis 6.9.
_PI3 = math.pi / 3
_Q2 = 130 * math.pi / 180
REGION_6_9_FREE = ((-_PI3, -_Q2, -9.0, -11.0), (_PI3, _Q2, 9.0, 11.0))
REGION_6_9_OBSTACLES = ((-_PI3, -_Q2, -5.0, -14.0), (_PI3, _Q2, 12.0, 14.0))
#: Thesis 6.5 / 6.6 / 6.9a: the joint limits x the largest speeds random controls reach.
REGION_6_5 = ((-_PI3, -_Q2, -15.0, -20.0), (_PI3, _Q2, 15.0, 20.0))
#: One-dof sampling domain of thesis 4.4 / 5.5: [-pi/3, pi/3] x [-12.5, 12.5].
REGION_1DOF = ((-_PI3, -12.5), (_PI3, 12.5))
#: Default two-dof region: the joint limits x +-12 / +-15 rad/s.  It covers the
#: unobstructed optimum's peak speeds in our model (7.71 / 12.02 rad/s), which the
#: thesis's +-9 / +-11 does not, with room for the faster detours around obstacles.
REGION_RA2 = ((-_PI3, -_Q2, -12.0, -15.0), (_PI3, _Q2, 12.0, 15.0))


@dataclass(frozen=True)
class PlannerConfig:
    """Every setting of a planning run besides the problem (arm, start, goal, obstacles)."""

    steering: str | None = None  # None: the arm's default steering
    iterations: int | None = None
    time_budget: float | None = 60.0  # wall-clock seconds
    neighbors: int = 50
    cutoff: float | None = None  # None: no cutoff distance
    goal_bias: float = 0.1
    velocity_weight: float = 0.1
    region: tuple | None = None  # ((lower...), (upper...)); None: joint limits x speed bounds
    metric: str = "euclidean"
    variant: str = "greedy"
    connect: str = "k-nearest"
    path_bias: float = 0.5
    informed: bool = False
    estimate_margin: float | None = None
    polish: bool = True  # polish the best path of each class to a verified local optimum
    batch: bool = True  # screen each rewire's connection attempts in one call (same tree)
    #: pass each connection attempt the time it must beat (the steering gives up on slower
    #: roots early); False steers every attempt in full, as the thesis did, so that its
    #: success counts compare with the thesis's (the same tree, about a third slower)
    steer_budget: bool = True
    #: share of the samples that no steering connects which are answered by a random
    #: bang-bang extension of their nearest vertex (forward propagation, as SST does); off,
    #: because in narrow passages it adds vertices that do not get through and takes
    #: iterations from the steering that does connect
    propagate: float = 0.0
    seed: int = 0
    preset: str | None = None  # the preset (or "default") this configuration came from

    def __post_init__(self):
        object.__setattr__(self, "velocity_weight", require_number(
            "velocity weight", self.velocity_weight, 0.0, MAX_VELOCITY_WEIGHT, lo_open=True))
        if self.metric not in ("euclidean", "simple-penalty", "complex-penalty"):
            raise ParameterError(f"unknown metric {self.metric!r}")
        if self.steering is not None and not isinstance(self.steering, str):
            raise ParameterError(f"steering must be a name, got {self.steering!r}")
        for name in ("polish", "informed", "batch", "steer_budget"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParameterError(f"{name} must be true or false, got {getattr(self, name)!r}")
        if self.region is not None:
            try:
                lo, hi = (np.asarray(b, dtype=float).reshape(-1) for b in self.region)
            except (TypeError, ValueError):
                raise ParameterError("region: a lower and an upper bound per state component, "
                                     f"got {self.region!r}") from None
            if lo.shape != hi.shape or not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
                raise ParameterError("region: finite lower and upper bounds of equal length")
            if np.any(np.abs(np.concatenate([lo, hi])) > MAX_REGION):
                raise ParameterError(f"region: bounds beyond +-{MAX_REGION:g} (rad, rad/s)")
            if np.any(lo >= hi):
                raise ParameterError("region: every lower bound must be below its upper bound")
            object.__setattr__(self, "region", (tuple(map(float, lo)), tuple(map(float, hi))))
        rrt = self.rrt_settings()  # the RRT* settings check their own ranges and types
        for name in ("iterations", "time_budget", "neighbors", "cutoff", "goal_bias", "seed",
                     "estimate_margin", "path_bias", "propagate"):
            object.__setattr__(self, name, getattr(rrt, name))

    def rrt_settings(self):
        from .rrt_star import RRTStarSettings
        return RRTStarSettings(iterations=self.iterations, time_budget=self.time_budget,
                               neighbors=self.neighbors, cutoff=self.cutoff,
                               goal_bias=self.goal_bias, seed=self.seed,
                               informed=self.informed, estimate_margin=self.estimate_margin,
                               variant=self.variant, connect=self.connect,
                               path_bias=self.path_bias, batch=self.batch,
                               steer_budget=self.steer_budget, propagate=self.propagate)

    def replace(self, **changes) -> PlannerConfig:
        return dataclasses.replace(self, **changes)

    def study_columns(self, seeds=None) -> dict:
        """The settings columns of a study's CSV row: seed, k, metric, region, variant, budget,
        then cutoff, goal bias, velocity weight and preset.  ``seeds``: the seeds of a row
        that sums up several runs (e.g. ``range(10)``; default: this configuration's seed)."""
        if seeds is None:
            seed = str(self.seed)
        else:
            seeds = sorted(seeds)
            contiguous = seeds == list(range(seeds[0], seeds[-1] + 1))
            seed = f"{seeds[0]}-{seeds[-1]}" if contiguous and len(seeds) > 1 else \
                " ".join(map(str, seeds))
        return {"seed": seed, "k": self.neighbors, "metric": self.metric,
                "region": region_label(self.region), "variant": f"{self.variant}, {self.connect}",
                "budget": (f"{self.iterations} iterations" if self.iterations is not None
                           else f"{self.time_budget:g} s"),
                "cutoff": "none" if self.cutoff is None else self.cutoff,
                "goal_bias": self.goal_bias, "velocity_weight": self.velocity_weight,
                "preset": self.preset or "custom"}

    def to_json(self) -> dict:
        d = dataclasses.asdict(self)
        if self.region is not None:
            d["region"] = [list(self.region[0]), list(self.region[1])]
        return d

    @classmethod
    def from_json(cls, data: dict) -> PlannerConfig:
        if not isinstance(data, dict):
            raise ParameterError(f"planner settings must be a mapping, got {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ParameterError(f"unknown planner settings: {', '.join(sorted(unknown))}")
        d = dict(data)
        region = d.get("region")
        if region is not None:
            if not isinstance(region, (list, tuple)) or len(region) != 2:
                raise ParameterError("region: [lower bounds, upper bounds]")
            d["region"] = (region[0], region[1])
        return cls(**d)


def region_label(region) -> str:
    """A sampling region in a few words: its speed bounds (the angles span the joint limits in
    every region of the house), e.g. ``w +-9 / +-11 rad/s``; None: ``default``."""
    if region is None:
        return "default"
    lo, hi = (np.asarray(b, dtype=float) for b in region)
    n = lo.size // 2
    parts = []
    for a, b in zip(lo[n:], hi[n:]):
        parts.append(f"+-{b:g}" if a == -b else f"[{a:g}, {b:g}]")
    return f"w {' / '.join(parts)} rad/s"


def default_config(arm_name: str) -> PlannerConfig:
    """The settings that measured best on each arm (see the module docstring)."""
    if arm_name == "ra2":
        return PlannerConfig(time_budget=60.0, neighbors=50, cutoff=None, metric="simple-penalty",
                             variant="greedy", path_bias=0.5, region=REGION_RA2, preset="default")
    if arm_name in ("ra1", "linear1"):
        return PlannerConfig(time_budget=30.0 if arm_name == "ra1" else 5.0, neighbors=50,
                             cutoff=None, metric="euclidean", variant="greedy", path_bias=0.5,
                             region=REGION_1DOF, preset="default")
    from ..arms.armfile import ARMS
    if arm_name in ARMS:  # an arm file's: the defaults of the built-in arm of its size,
        # sampling its own joint limits x speed bounds
        like = default_config("ra2" if ARMS[arm_name].ndof == 2 else "ra1")
        return like.replace(region=None)
    raise ParameterError(f"no planner defaults for arm {arm_name!r}")


#: The thesis's settings tables, exactly (arm, PlannerConfig).  Budgets are the
#: tables' iteration counts (6.5's "1 hour" is a wall-clock budget).  The thesis's
#: planner had no polish step, so the presets turn it off.
PRESETS = {
    # 4.4.3 (linear arm, analytic steering): 10 000 iterations, k 200, cutoff 0.5, goal 10 %
    "thesis-4.4": ("linear1", PlannerConfig(
        steering="analytic", iterations=10000, time_budget=None, neighbors=200, cutoff=0.5,
        goal_bias=0.1, region=REGION_1DOF, variant="standard", path_bias=0.0, polish=False,
        preset="thesis-4.4")),
    # 5.5.3 (ra1, numerical bang-bang steering): the same table
    "thesis-5.5": ("ra1", PlannerConfig(
        steering="bang-bang", iterations=10000, time_budget=None, neighbors=200, cutoff=0.5,
        goal_bias=0.1, region=REGION_1DOF, variant="standard", path_bias=0.0, polish=False,
        preset="thesis-5.5")),
    # 6.5.2 (ra2, standard RRT*, k-nearest approach): 1 hour, k 50, cutoff 1, goal 10 %
    "thesis-6.5": ("ra2", PlannerConfig(
        steering="bang-bang", iterations=None, time_budget=3600.0, neighbors=50, cutoff=1.0,
        goal_bias=0.1, region=REGION_6_5, variant="standard", connect="k-nearest",
        path_bias=0.0, polish=False, preset="thesis-6.5")),
    # 6.6.2 (greedy RRT*): 1000 iterations, k 50, no goal sampling and no cutoff
    "thesis-6.6": ("ra2", PlannerConfig(
        steering="bang-bang", iterations=1000, time_budget=None, neighbors=50, cutoff=None,
        goal_bias=0.0, region=REGION_6_5, variant="greedy", path_bias=0.0, polish=False,
        preset="thesis-6.6")),
    # 6.9.3 run c: greedy, simple penalty (6.8), velocity weight 0.01 (6.8.3), 5000
    # iterations, k 50, region +-9 / +-11, cutoff 1.0
    "thesis-6.9c": ("ra2", PlannerConfig(
        steering="bang-bang", iterations=5000, time_budget=None, neighbors=50, cutoff=1.0,
        goal_bias=0.0, velocity_weight=0.01, region=REGION_6_9_FREE, metric="simple-penalty",
        variant="greedy", path_bias=0.0, polish=False, preset="thesis-6.9c")),
    # 6.9.3 run d (the final configuration): as c with k 100
    "thesis-6.9d": ("ra2", PlannerConfig(
        steering="bang-bang", iterations=5000, time_budget=None, neighbors=100, cutoff=1.0,
        goal_bias=0.0, velocity_weight=0.01, region=REGION_6_9_FREE, metric="simple-penalty",
        variant="greedy", path_bias=0.0, polish=False, preset="thesis-6.9d")),
}


def preset_config(name: str) -> tuple[str, PlannerConfig]:
    """(arm, PlannerConfig) of a thesis preset; ParameterError for an unknown name."""
    if name not in PRESETS:
        raise ParameterError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[name]


def resolve_config(arm_name: str, preset: str | None = None, base: PlannerConfig | None = None,
                   **changes) -> PlannerConfig:
    """The configuration of a run: ``base`` or the preset or the arm's defaults, with changes."""
    if base is None:
        if preset is not None:
            preset_arm, base = preset_config(preset)
            if preset_arm != arm_name:
                raise ParameterError(f"preset {preset!r} is for arm {preset_arm}, not {arm_name}")
        else:
            base = default_config(arm_name)
    known = {f.name for f in dataclasses.fields(PlannerConfig)}
    unknown = sorted(set(changes) - known)
    if unknown:
        raise ParameterError(f"unknown planner settings: {', '.join(unknown)}")
    changes = {k: v for k, v in changes.items() if v is not None}  # None: not given
    if "iterations" in changes and "time_budget" in changes:
        raise ParameterError("give one budget: iterations or time_budget, not both")
    if changes.get("cutoff") == math.inf:
        changes["cutoff"] = None  # an infinite cutoff is none
    # one budget given: it replaces the other
    if "iterations" in changes:
        changes.setdefault("time_budget", None)
    if "time_budget" in changes:
        changes.setdefault("iterations", None)
    if not changes:
        return base
    custom = base.replace(**changes)
    changed = sorted(k for k in changes if getattr(custom, k) != getattr(base, k))
    if not changed:
        return base
    return custom.replace(preset=f"{base.preset} (changed: {', '.join(changed)})")


def resumed_config(config: PlannerConfig, iterations=None, time_budget=None,
                   **others) -> PlannerConfig:
    """The configuration of a resumed run (its saved one), with a new budget if given.

    A resumed run keeps its problem and settings; only the budget may change.
    """
    if others:
        raise ParameterError("a resumed run takes its own settings; only iterations / "
                             f"time_budget may be given, not {', '.join(sorted(others))}")
    if iterations is None and time_budget is None:
        return config
    return config.replace(iterations=iterations, time_budget=time_budget)


__all__ = ["PRESETS", "REGION_6_5", "REGION_6_9_FREE", "REGION_6_9_OBSTACLES", "REGION_RA2",
           "PlannerConfig", "default_config", "preset_config", "region_label", "resolve_config",
           "resumed_config"]
