"""The steering's time lower bound is admissible: never above a real trajectory's duration.

Two references per arm: the generating trajectories of random reachable
pairs (any trajectory between the two states takes at least the bound; random
controls over 20 intervals of at most 0.1 / 0.01 / 0.002 s, so the short ones
test the bound where it is tight), and the steering's own time-optimal answers.
The planner prunes with the bound (choose-parent, rewiring, goal attempts,
informed sampling), so a bound above a true duration would drop real
connections.
"""

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.steering.pairs import reachable_pairs


@pytest.mark.parametrize("name", ["ra1", "ra2", "linear1"])
def test_bound_never_exceeds_a_generating_trajectory(name):
    arm = rd.load_arm(name)
    steer = rd.make_steering(arm)
    worst = 0.0
    for max_interval, seed in ((0.1, 1), (0.01, 2), (0.002, 3)):
        pairs = reachable_pairs(arm, 1500, max_interval, seed=seed, start_speed=8.0 if
                                arm.ndof == 2 else 5.0)
        A = np.array([p[0] for p in pairs])
        B = np.array([p[1] for p in pairs])
        T = np.array([p[2] for p in pairs])
        lb = steer.time_lower_bound(A, B)
        assert lb.shape == T.shape and np.all(np.isfinite(lb)) and np.all(lb >= 0)
        assert np.all(lb <= T), (name, max_interval, float(np.max(lb - T)))
        worst = max(worst, float(np.max(lb / T)))
    # the bound is not trivially zero: on the shortest pairs it comes within a few tens of
    # percent of the generating duration (measured: median 0.84 on ra2)
    assert worst > 0.5


@pytest.mark.parametrize("name", ["ra1", "ra2"])
def test_bound_never_exceeds_the_steering_optimum(name):
    arm = rd.load_arm(name)
    opts = {"enforce_limits": False} if name == "ra2" else {}
    steer = rd.make_steering(arm, "bang-bang", **opts)
    pairs = reachable_pairs(arm, 60, 0.1, seed=11)
    n = 0
    for x0, xg, _T in pairs + [(arm.default_start, arm.default_goal, None)]:
        res = steer(x0, xg)
        if not res.success:
            continue
        n += 1
        lb = float(steer.time_lower_bound(x0, xg[None, :])[0])
        assert 0.0 < lb <= res.duration, (x0, xg, lb, res.duration)
    assert n >= 50
