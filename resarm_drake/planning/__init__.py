"""Sampling-based planning: RRT* over interfaces (sampler, metric, steering, validity).

The names below are imported on first use (PEP 562): a run whose map proves at once that
no motion exists loads none of the compiled steering.
"""

from .._lazy import lazy_attributes

#: name -> module (relative to this package) that defines it
_WHERE = {"ScaledEuclidean": ".metrics", "PRESETS": ".presets", "PlannerConfig": ".presets",
          "default_config": ".presets", "resolve_config": ".presets", "PlanResult": ".result",
          "PlanStatus": ".result", "RRTStar": ".rrt_star", "RRTStarSettings": ".rrt_star",
          "TreeResult": ".rrt_star", "build_planner": ".runner", "default_region": ".runner",
          "BoxSampler": ".sampling", "InformedSampler": ".sampling",
          "PathBiasedSampler": ".sampling", "Scenario": ".scenario",
          "JointLimitValidity": ".validity"}


__getattr__, __dir__ = lazy_attributes(globals(), _WHERE)

__all__ = sorted(_WHERE)
