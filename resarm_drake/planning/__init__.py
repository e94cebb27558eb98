"""Sampling-based planning: RRT* over interfaces (sampler, metric, steering, validity)."""

from .metrics import ScaledEuclidean
from .rrt_star import PlanResult, RRTStar, RRTStarSettings
from .runner import build_planner, default_region, plan_from_cli
from .sampling import BoxSampler
from .validity import JointLimitValidity

__all__ = ["BoxSampler", "JointLimitValidity", "PlanResult", "RRTStar", "RRTStarSettings",
           "ScaledEuclidean", "build_planner", "default_region", "plan_from_cli"]
