"""Building an RRT* on an arm and verifying its best path (used by ``.api`` and the studies)."""

from __future__ import annotations


import numpy as np

from ..errors import ParameterError
from .metrics import make_metric
from .rrt_star import RRTStar, RRTStarSettings
from .sampling import BoxSampler, MapSampler
from .validity import JointLimitValidity, ObstacleValidity



def build_planner(arm, steer, start, goal, settings: RRTStarSettings, region, velocity_weight,
                  metric: str = "euclidean", obstacles=(), penalty=(1.5, 1.5), cspace=None):
    """An RRT* on ``arm``: box sampler, the named metric, joint limits (and obstacles).

    ``cspace``: a configuration-space map; the sampler then draws only configurations whose
    cell may be free (``MapSampler``).
    """
    rng = np.random.default_rng(settings.seed)
    if cspace is not None:
        sampler = MapSampler(region[0], region[1], goal, settings.goal_bias, rng, cspace)
    else:
        sampler = BoxSampler(region[0], region[1], goal, settings.goal_bias, rng)
    omega_max = np.maximum(np.abs(region[0][arm.ndof:]), np.abs(region[1][arm.ndof:]))
    metric_fn = make_metric(metric, arm.ndof, velocity_weight, penalty, omega_max)
    if obstacles:
        validity = ObstacleValidity(arm, obstacles)
    else:
        validity = JointLimitValidity(arm.joint_lower, arm.joint_upper)
    return RRTStar(start, goal, steer, metric_fn, sampler, validity, settings)


def default_region(arm):
    """Joint limits x the velocity bounds (thesis eq. 4.29 for one dof: +-12.5 rad/s)."""
    if arm.unlimited_joints:
        raise ParameterError(f"arm {arm.name}: plan needs limits on every joint (its map and "
                             f"samples cover them); joint {arm.unlimited_joints[0] + 1} has "
                             "none (optimal and collocate take it)")
    return (np.r_[arm.joint_lower, arm.velocity_lower], np.r_[arm.joint_upper, arm.velocity_upper])


def region_of(arm, config):
    """The sampling region of a PlannerConfig on ``arm`` (its own, or the default), checked."""
    if config.region is None:
        return default_region(arm)
    lo, hi = (np.asarray(b, dtype=float) for b in config.region)
    if lo.size != arm.nx:
        raise ParameterError(f"region needs {arm.nx} lower and upper bounds "
                             f"({' '.join(arm.state_names())}), got {lo.size}")
    return lo, hi


def verify_plan(scene, planner):
    """Independent re-simulation of the planner's best trajectory in ``scene`` (a
    ``resarm_drake.scene.Scene``; DOP853 on the plant, the certified clearance).

    Returns a ``Verification``, or None without a path.
    """
    res = planner.result()
    if not res.segments:
        return None
    # the goal vertex is within goal_tolerance; the re-simulation of the whole path may
    # add the compiled integrator's error (< 1e-7 per edge, H_MAX) on top
    return scene.check(res.segments, planner.settings.goal_tolerance + 1e-6)


__all__ = ["build_planner", "default_region", "region_of", "verify_plan"]
