"""Sampling-based planning: RRT* over interfaces (sampler, metric, steering, validity)."""

from .api import plan, resolve_config
from .metrics import ScaledEuclidean
from .presets import PRESETS, PlannerConfig, default_config
from .rrt_star import PlanResult, RRTStar, RRTStarSettings
from .runner import build_planner, default_region
from .sampling import BoxSampler
from .validity import JointLimitValidity

__all__ = ["PRESETS", "BoxSampler", "JointLimitValidity", "PlanResult", "PlannerConfig", "RRTStar",
           "RRTStarSettings", "ScaledEuclidean", "build_planner", "default_config",
           "default_region", "plan", "resolve_config"]
