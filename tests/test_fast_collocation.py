"""The compiled collocation of the seeds against the Drake diagram and DirectCollocation."""

import numpy as np
import pytest

from resarm_drake.arms import load_arm
from resarm_drake.arms.fast.layout import pack_params
from resarm_drake.collocation import collocate, linear_guess, smooth_diagram
from resarm_drake.errors import ParameterError
from resarm_drake.fast_collocation import _defect, defect_and_jacobian, fast_collocate, smooth_field


@pytest.mark.parametrize("name", ["linear1", "ra1", "ra2"])
@pytest.mark.parametrize("width", [0.05, 1.0])
def test_the_compiled_field_is_the_diagrams(name, width):
    arm = load_arm(name)
    n = arm.ndof
    diagram, _ = smooth_diagram(arm, width)
    context = diagram.CreateDefaultContext()
    P = pack_params(arm.params)
    rng = np.random.default_rng(3)
    for _ in range(25):
        x = rng.uniform(-2.0, 2.0, 2 * n)
        u = rng.uniform(-1.0, 1.0, n) * arm.torque_limits
        context.SetContinuousState(x)
        diagram.get_input_port(0).FixValue(context, u)
        ref = diagram.EvalTimeDerivatives(context).CopyToVector()
        # both are closed forms of the same model: equal up to rounding (1e-9 relative,
        # the fast path's check at load)
        np.testing.assert_allclose(smooth_field(x, u, P, width), ref, rtol=1e-9,
                                   atol=1e-9 * max(1.0, np.abs(ref).max()))


def test_the_defect_vanishes_on_an_accurate_integration_and_its_jacobian_is_the_slope():
    arm = load_arm("ra2")
    P = pack_params(arm.params)
    x0 = np.array([-0.5, 0.3, 2.0, -1.0])
    u = np.array([0.7, -0.4]) * arm.torque_limits
    T, intervals = 0.05, 10
    h = T / intervals
    x = x0.copy()
    steps = 2000
    for _ in range(steps):  # RK4 at h / 2000: its error is far below the scheme's own
        dt = h / steps
        k1 = smooth_field(x, u, P, 1.0)
        k2 = smooth_field(x + dt / 2 * k1, u, P, 1.0)
        k3 = smooth_field(x + dt / 2 * k2, u, P, 1.0)
        k4 = smooth_field(x + dt * k3, u, P, 1.0)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    z = np.concatenate([[T], x0, u, x, u])
    d, jac = defect_and_jacobian(z, 2, intervals, P, 1.0)
    # Hermite-Simpson's local error is O(h^5): at h = 5 ms and accelerations of ~1e2 rad/s^2
    # it is far below 1e-6
    assert np.abs(d).max() < 1e-6
    rng = np.random.default_rng(0)
    for _ in range(5):
        dz = rng.normal(size=z.size) * 1e-5
        lin = _defect(z + dz, 2, intervals, P, 1.0) - _defect(z - dz, 2, intervals, P, 1.0)
        np.testing.assert_allclose(jac @ (2 * dz), lin, rtol=1e-5, atol=1e-12)


@pytest.mark.slow  # 10-18 s: the default suite stays within minutes
def test_it_finds_directcollocations_optimum_on_the_one_dof_arm():
    arm = load_arm("ra1")
    start, goal = arm.default_start, arm.default_goal
    ref = collocate(arm, start, goal, init="linear", knots=21, check=False)
    ts, xs = linear_guess(start, goal, 21)
    got = fast_collocate(arm, start, goal, ts, xs)
    assert ref.success and got.success
    # the same transcription of the same model: the same optimum up to SNOPT's tolerances
    assert got.duration == pytest.approx(ref.duration, rel=1e-6)


def test_a_bad_guess_is_a_parameter_error():
    arm = load_arm("ra2")
    with pytest.raises(ParameterError):
        fast_collocate(arm, arm.default_start, arm.default_goal, np.linspace(0, 1, 3),
                       np.zeros((3, 4)))


def test_a_blocks_defects_are_the_intervals_and_its_pattern_holds_every_nonzero():
    from resarm_drake.fast_collocation import block_defects, block_defects_and_jacobian, block_pattern
    arm = load_arm("ra2")
    n, count, intervals = 2, 4, 30
    P = pack_params(arm.params)
    rng = np.random.default_rng(3)
    z = np.concatenate([[0.9], rng.normal(size=(count + 1) * 3 * n)])
    d, jac = block_defects_and_jacobian(z, n, intervals, P, 0.05)
    np.testing.assert_array_equal(d, block_defects(z, n, intervals, P, 0.05))
    w = 3 * n
    for k in range(count):  # each interval's defect, on its own [T, x_k, u_k, x_k+1, u_k+1]
        zk = np.concatenate([z[:1], z[1 + k * w:1 + (k + 2) * w]])
        np.testing.assert_array_equal(d[k * 2 * n:(k + 1) * 2 * n], _defect(zk, n, intervals, P, 0.05))
    mask = np.zeros_like(jac, dtype=bool)
    rows, cols = zip(*block_pattern(count, n))
    mask[list(rows), list(cols)] = True
    assert np.all(jac[~mask] == 0.0) and np.count_nonzero(jac[mask]) > 0.9 * mask.sum()


def test_the_capsule_clearance_is_the_exact_one_and_its_jacobian_the_slope():
    from resarm_drake.collision import FastCollisionChecker, as_obstacles
    from resarm_drake.collocation import capsule_clearance, capsule_geometry
    arm = load_arm("ra2")
    obstacles = as_obstacles([(0.6, 0.25, 0.1), (0.5, -0.3, 0.15), (-0.4, 0.6, 0.05)])
    geometry = capsule_geometry(arm, obstacles)
    Q = np.random.default_rng(4).uniform(arm.joint_lower, arm.joint_upper, (3000, 2))
    g, J = capsule_clearance(geometry, Q)
    assert g.shape == (3000, 2 * 3) and J.shape == (3000, 6, 2)
    # g >= 0 exactly where the closed-form checker of the verification finds the arm clear
    clear = FastCollisionChecker(arm, obstacles).clearance(Q) >= 0.0
    assert 0 < clear.sum() < len(Q)
    np.testing.assert_array_equal(g.min(axis=1) >= 0.0, clear)
    h = 1e-6  # central differences: truncation ~ h^2 |g'''| and rounding ~ 1e-16 / h, both < 1e-8
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        slope = (capsule_clearance(geometry, Q + e)[0] - capsule_clearance(geometry, Q - e)[0]) / (2 * h)
        np.testing.assert_allclose(J[:, :, i], slope, atol=1e-7)
