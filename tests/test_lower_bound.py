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


@pytest.mark.parametrize("name", ["ra1", pytest.param("ra2", marks=pytest.mark.slow),
                                  "linear1"])  # ra2: 10 s, with the long runs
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


def _double_integrator_min_time_numpy(x_from, X_to, accel):
    """The numpy array code that the compiled ``double_integrator_min_time`` replaced, kept
    here as the reference it is tested against bit for bit."""
    A, B = np.atleast_2d(x_from), np.atleast_2d(X_to)
    th0, w0, th1, w1 = np.broadcast_arrays(A[:, 0], A[:, 1], B[:, 0], B[:, 1])
    best = np.full(th1.shape, np.inf)
    for s in (1.0, -1.0):
        v2 = s * accel * (th1 - th0) + 0.5 * (w0 * w0 + w1 * w1)
        ok = v2 >= 0
        v = s * np.sqrt(np.where(ok, v2, 0.0))
        t1 = s * (v - w0) / accel
        t2 = s * (v - w1) / accel
        ok &= (t1 >= -1e-12) & (t2 >= -1e-12)
        best = np.where(ok, np.minimum(best, t1 + t2), best)
    return best


def test_compiled_bound_gives_the_bits_of_the_array_version():
    """The compiled bound replaced some thirty numpy operations per call; on random pairs,
    reachable or not, and every broadcast shape it gives the same bits as the array code."""
    from resarm_drake.steering.common import BOUND_SLACK, double_integrator_min_time
    rng = np.random.default_rng(5)
    for name in ("ra1", "ra2"):
        steer = rd.make_steering(rd.load_arm(name))
        n = 2 * steer.arm.ndof
        A = rng.uniform(-3.0, 3.0, (500, n)) * rng.uniform(0.0, 1.0, (500, 1))
        B = rng.uniform(-3.0, 3.0, (500, n))
        B[:50] = A[:50]  # zero-length pairs
        if name == "ra1":
            ref = _double_integrator_min_time_numpy(A, B, steer.max_acceleration)
        else:
            a1, a2, a12 = steer.max_acceleration
            ref = np.maximum(_double_integrator_min_time_numpy(A[:, [0, 2]], B[:, [0, 2]], a1),
                             _double_integrator_min_time_numpy(A[:, [1, 3]], B[:, [1, 3]], a2))
            ref = np.maximum(ref, _double_integrator_min_time_numpy(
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
                          _double_integrator_min_time_numpy(X, Y, 7.0))
