"""Sampling-based planning: RRT* over interfaces (sampler, metric, steering, validity)."""

from .metrics import ScaledEuclidean
from .presets import PRESETS, PlannerConfig, default_config, resolve_config
from .result import PlanResult, PlanStatus
from .rrt_star import RRTStar, RRTStarSettings, TreeResult
from .runner import build_planner, default_region
from .sampling import BoxSampler, InformedSampler, PathBiasedSampler
from .scenario import Scenario
from .validity import JointLimitValidity

__all__ = ["PRESETS", "BoxSampler", "InformedSampler", "JointLimitValidity", "PathBiasedSampler",
           "PlanResult", "PlanStatus", "PlannerConfig", "RRTStar", "RRTStarSettings",
           "ScaledEuclidean", "Scenario", "TreeResult", "build_planner", "default_config",
           "default_region", "resolve_config"]
