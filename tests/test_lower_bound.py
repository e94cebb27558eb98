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


def test_compiled_bound_gives_the_bits_of_the_array_version():
    """The compiled bound replaced some thirty numpy operations per call; on random pairs,
    reachable or not, and every broadcast shape it gives the same bits as the array code."""
    from resarm_drake.steering.common import (BOUND_SLACK, double_integrator_min_time,
                                              double_integrator_min_time_numpy)
    rng = np.random.default_rng(5)
    for name in ("ra1", "ra2"):
        steer = rd.make_steering(rd.load_arm(name))
        n = 2 * steer.arm.ndof
        A = rng.uniform(-3.0, 3.0, (500, n)) * rng.uniform(0.0, 1.0, (500, 1))
        B = rng.uniform(-3.0, 3.0, (500, n))
        B[:50] = A[:50]  # zero-length pairs
        if name == "ra1":
            ref = double_integrator_min_time_numpy(A, B, steer.max_acceleration)
        else:
            a1, a2, a12 = steer.max_acceleration
            ref = np.maximum(double_integrator_min_time_numpy(A[:, [0, 2]], B[:, [0, 2]], a1),
                             double_integrator_min_time_numpy(A[:, [1, 3]], B[:, [1, 3]], a2))
            ref = np.maximum(ref, double_integrator_min_time_numpy(
                A[:, [0, 2]] + A[:, [1, 3]], B[:, [0, 2]] + B[:, [1, 3]], a12))
            ref = np.maximum(ref - BOUND_SLACK, 0.0)
        assert np.array_equal(steer.time_lower_bound(A, B), ref)
        assert np.array_equal(steer.time_lower_bound(A[7], B), steer.time_lower_bound(
            np.repeat(A[7:8], 500, axis=0), B))
        assert np.array_equal(steer.time_lower_bound(A, B[3]), steer.time_lower_bound(
            A, np.repeat(B[3:4], 500, axis=0)))
        assert steer.time_lower_bound(A[0], B[:0]).shape == (0,)
        with pytest.raises(rd.ParameterError, match="broadcast"):
            steer.time_lower_bound(A[:3], B[:4])
    X = rng.uniform(-2, 2, (300, 2))
    Y = rng.uniform(-2, 2, (300, 2))
    assert np.array_equal(double_integrator_min_time(X, Y, 7.0),
                          double_integrator_min_time_numpy(X, Y, 7.0))
