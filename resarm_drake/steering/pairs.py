"""Start/goal pairs that are known to be connected (the protocol of thesis 6.7.2).

Each goal is made by integrating the model forward from its start under
random controls: 20 intervals, each with a torque drawn uniformly in
[-Tmax, Tmax] per motor and a duration drawn uniformly in [0, max_interval]
(so the generating trajectory lasts at most 20 * max_interval; the thesis's
0.1 / 0.05 / 0.025 / 0.01 s give the 2 / 1 / 0.5 / 0.2 s sets of Fig. 6.15).
Starts are uniform within the joint limits with speeds uniform in
[-start_speed, start_speed].  A pair is kept when its goal lies in the
arm's state bounds, and with ``within_limits`` only when the generating
trajectory also stays within the joint limits (so that a trajectory within
them exists).
"""

from __future__ import annotations

import numpy as np

from ..arms.fast import FastArm
from ..errors import ParameterError

N_INTERVALS = 20


def reachable_pairs(arm, n: int, max_interval: float = 0.1, seed: int = 0,
                    within_limits: bool = False, start_speed: float = 5.0):
    """``n`` (start, goal, generating duration [s]) triples for ``arm``; same seed, same pairs."""
    if n < 1 or not max_interval > 0:
        raise ParameterError("need n >= 1 pairs and max_interval > 0")
    rng = np.random.default_rng(seed)
    fast = FastArm(arm.params)
    k = arm.ndof
    out = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > 1000 * n:
            raise ParameterError("could not generate pairs within the state bounds")
        x0 = np.concatenate([rng.uniform(arm.joint_lower, arm.joint_upper),
                             rng.uniform(-start_speed, start_speed, k)])
        torques = rng.uniform(-1.0, 1.0, (N_INTERVALS, k)) * arm.torque_limits
        durations = rng.uniform(0.0, max_interval, N_INTERVALS)
        sim = fast.simulate(x0, torques, durations, record=within_limits)
        xf, lo, hi = sim.xf, sim.qmin, sim.qmax
        if np.any(xf[k:] < arm.velocity_lower) or np.any(xf[k:] > arm.velocity_upper):
            continue
        if np.any(xf[:k] < arm.joint_lower) or np.any(xf[:k] > arm.joint_upper):
            continue
        if within_limits and (np.any(lo < arm.joint_lower) or np.any(hi > arm.joint_upper)
                              or not arm.within_velocity_limits(sim.states)):
            continue  # within_limits: the joint and the velocity limits all along
        out.append((x0, xf, float(durations.sum())))
    return out
