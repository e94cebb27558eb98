"""The compiled closed form equals the MultibodyPlant model; the integrator and its gradients are right."""

import numpy as np
import pytest

from resarm_drake.arms.fast import FastArm
from resarm_drake.arms.simulate import resimulate
from conftest import random_states

N_SAMPLES = 1000
RTOL = 1e-9  # the bound; both sides are double-precision closed forms


def _random_inputs(arm, rng):
    xs = random_states(arm, rng, N_SAMPLES)
    n = arm.ndof
    # a quarter of the samples have motor axes exactly at rest, to exercise the sticking rule
    J = arm.motor_jacobian
    for k in range(0, N_SAMPLES, 4):
        j = rng.integers(n)
        v = xs[k, n:]
        row = J[j]
        xs[k, n:] = v - row * (row @ v) / (row @ row)
    xs[1::8, n:] = 0.0  # all axes at rest
    taus = rng.uniform(-1.2, 1.2, size=(N_SAMPLES, n)) * arm.torque_limits
    return xs, taus


@pytest.mark.parametrize("name", ["linear1", "ra1", "ra2"])
def test_fast_path_equals_plant(arms, rng, name):
    arm = arms[name]
    fast = FastArm(arm.params)
    xs, taus = _random_inputs(arm, rng)
    n = arm.ndof
    for x, tau in zip(xs, taus):
        q, v = x[:n], x[n:]
        M = arm.mass_matrix(q)
        np.testing.assert_allclose(fast.mass_matrix(q), M, rtol=RTOL, atol=RTOL * np.abs(M).max(),
                                   err_msg=f"mass matrix at {x}")
        c = arm.bias_term(q, v)
        scale = RTOL * max(1.0, np.abs(c).max())
        np.testing.assert_allclose(fast.bias_term(q, v), c, rtol=RTOL, atol=scale,
                                   err_msg=f"bias term at {x}")
        assert fast.spring_torque(q[0]) == pytest.approx(arm.spring_torque(q[0]), rel=RTOL, abs=1e-12)
        vd, fr, st = arm.acceleration(x, tau)
        vd_f, fr_f, st_f = fast.acceleration(x, tau)
        assert st == st_f, f"sticking differs at {x}, {tau}"
        np.testing.assert_allclose(vd_f, vd, rtol=RTOL, atol=RTOL * max(1.0, np.abs(vd).max()),
                                   err_msg=f"acceleration at {x}, {tau}")
        np.testing.assert_allclose(fr_f, fr, rtol=RTOL, atol=1e-12, err_msg=f"friction at {x}, {tau}")


def test_one_dof_sticking_is_eq_5_1(arms):
    """At rest the arm sticks iff |Ts + Tm| <= fc, else slips with fc opposing (eq. 5.1)."""
    arm = arms["ra1"]
    fc = 0.4793
    for theta in np.linspace(-1.0, 1.0, 21):
        ts = arm.spring_torque(theta)
        for tm in (-ts + 0.9 * fc, -ts - 0.9 * fc, -ts + 1.1 * fc, -ts - 1.1 * fc):
            vd, fr, stuck = arm.acceleration([theta, 0.0], [tm])
            net = ts + tm
            if abs(net) <= fc:
                assert stuck[0] and vd[0] == 0.0 and fr[0] == pytest.approx(-net)
            else:
                assert not stuck[0]
                assert fr[0] == pytest.approx(-np.sign(net) * fc)
                assert vd[0] == pytest.approx((net - np.sign(net) * fc) / 0.0637686, rel=1e-9)


def test_ra2_coupled_sticking_at_default_start(arms):
    """docs/model.md: under (+Tmax1, +Tmax2) joint 1 stays at rest; under (+Tmax1, -Tmax2) it moves."""
    arm = arms["ra2"]
    t1, t2 = arm.torque_limits
    vd, fr, stuck = arm.acceleration(arm.default_start, [t1, t2])
    assert stuck == (True, False)
    assert vd[0] == 0.0 and abs(fr[0]) <= 0.4793
    vd, fr, stuck = arm.acceleration(arm.default_start, [t1, -t2])
    assert stuck == (False, False) and vd[0] > 1.0


def test_two_dof_mode_choice_equals_dense_rule(arms, rng):
    """The integrator's closed-form friction-mode choice (two_dof._choose_mode2) picks the mode
    of the dense coupled rule (fast.acceleration, which the plant test above checks) on
    states with one or both motor axes exactly at rest, torques from small to beyond Tmax;
    all nine modes occur."""
    from resarm_drake.arms.fast import two_dof

    arm = arms["ra2"]
    P = FastArm(arm.params).P
    wk = two_dof._work()
    J = arm.motor_jacobian
    seen = set()
    for k in range(6000):
        y = rng.uniform(-3.0, 3.0, 2)
        if k % 3 == 0:
            y[:] = 0.0
        else:
            y[k % 3 - 1] = 0.0
        x = np.concatenate([rng.uniform(-2.0, 2.0, 2), np.linalg.solve(J, y)])
        u = rng.uniform(-1.2, 1.2, 2) * arm.torque_limits * rng.choice([0.05, 0.3, 1.0])
        mode = two_dof._choose_mode2(x, u, P, wk)
        assert np.array_equal(mode, two_dof._choose_mode2_dense(x, u, P)), (x, u)
        seen.add(tuple(int(m) for m in mode))
    assert len(seen) == 9


@pytest.mark.parametrize("name", ["linear1", "ra1"])
def test_gradients_match_finite_differences(arms, rng, name):
    fast = FastArm(arms[name].params)
    tmax = arms[name].torque_limits[0]
    for x0 in random_states(arms[name], rng, 20):
        durs = rng.uniform(0.02, 0.3, size=3)
        tq = np.array([tmax, -tmax, tmax])
        _xf, G, *_ = fast.simulate(x0, tq, durs)
        for i in range(3):
            e = np.zeros(3)
            e[i] = 1e-6
            xp, *_ = fast.simulate(x0, tq, durs + e)
            xm, *_ = fast.simulate(x0, tq, durs - e)
            fd = (xp - xm) / 2e-6
            # central differences: error ~ e^2 * x''' away from friction switches; a switch
            # inside the stencil adds a one-sided error of order e * jump(a) ~ 1e-4
            np.testing.assert_allclose(G[:, i], fd, rtol=1e-4, atol=5e-4, err_msg=f"{x0}, {durs}")


@pytest.mark.parametrize("name", ["linear1", "ra1"])
def test_compiled_integrator_matches_plant_resimulation(arms, rng, name):
    """RK4 at 2 ms with located friction events vs DOP853 (rtol 1e-11) on the plant."""
    arm = arms[name]
    fast = FastArm(arm.params)
    tmax = arm.torque_limits[0]
    for x0 in random_states(arm, rng, 10):
        durs = rng.uniform(0.02, 0.25, size=3)
        tq = np.array([-tmax, tmax, -tmax]) * rng.choice([-1, 1])
        xf, *_ = fast.simulate(x0, tq, durs)
        sim = resimulate(arm, x0, [([t], d) for t, d in zip(tq, durs)])
        # RK4 global error at h = 2 ms is ~1e-9 here (see steering.common.H_MAX)
        np.testing.assert_allclose(xf, sim.final_state, atol=1e-7, err_msg=f"{x0}, {durs}")


@pytest.mark.parametrize("name", ["ra1", "ra2"])
def test_segment_ends_are_the_prefix_simulations(arms, rng, name):
    """``segment_ends[k]`` (what a steering result reports as its switch states) is the end
    state of simulating the first k + 1 segments alone, bit for bit, recorded or not; the
    last row is the end state."""
    arm = arms[name]
    fast = FastArm(arm.params)
    n = arm.ndof
    for x0 in random_states(arm, rng, 8):
        tq = rng.uniform(-1.0, 1.0, (4, n)) * arm.torque_limits
        tq = tq.reshape(-1) if n == 1 else tq
        durs = rng.uniform(0.0, 0.15, 4)
        for record in (False, True):
            r = fast.simulate(x0, tq, durs, record=record)
            np.testing.assert_array_equal(r.segment_ends[-1], r.xf)
            for k in range(1, 4):
                np.testing.assert_array_equal(r.segment_ends[k - 1],
                                              fast.simulate(x0, tq[:k], durs[:k]).xf)


def test_screen_spring_table_is_the_closed_form_within_its_stated_error(arms, rng):
    """The two-dof screen's spring table (kernels.with_spring_table at the screen's
    spacing): within 1e-9 Nm (torque) and 1e-5 Nm/rad (slope) of the closed form, measured
    1.8e-10 and 2.7e-7 at 2 mrad; the closed form outside the table's range."""
    from resarm_drake.arms.fast.kernels import spring_torque_and_slope
    from resarm_drake.arms.fast.kernels import with_spring_table
    from resarm_drake.arms.fast.layout import SP_TN
    from resarm_drake.steering.bang_bang_two_dof import SCREEN_SPRING_TABLE
    arm = arms["ra2"]
    P = FastArm(arm.params).P
    pad, spacing = SCREEN_SPRING_TABLE
    lo, hi = arm.joint_lower[0] - pad, arm.joint_upper[0] + pad
    Pt = with_spring_table(P, lo, hi, spacing)
    inside = np.concatenate([rng.uniform(lo, hi, 20000), lo + spacing * np.arange(50)])
    exact = np.array([spring_torque_and_slope(t, P) for t in inside])
    table = np.array([spring_torque_and_slope(t, Pt) for t in inside])
    assert np.max(np.abs(table[:, 0] - exact[:, 0])) < 1e-9
    assert np.max(np.abs(table[:, 1] - exact[:, 1])) < 1e-5
    assert np.max(np.abs(table[:, 0] - exact[:, 0])) > 0.0  # it is the table, not the formula
    last = lo + spacing * (Pt[SP_TN] - 1)  # the last knot, at or just above the range
    assert hi <= last < hi + spacing
    for t in (lo - 0.3, lo - 1e-9, last + 1e-9, last + 2.0):
        assert spring_torque_and_slope(t, Pt) == spring_torque_and_slope(t, P)
    # an arm without a spring (linear1) has nothing to tabulate
    P1 = FastArm(arms["linear1"].params).P
    assert spring_torque_and_slope(0.3, with_spring_table(P1, -1.0, 1.0, 1e-3)) == (0.0, 0.0)


def test_screen_with_the_spring_table_finds_the_closed_forms_answers(arms):
    """The screen on the table and on the closed form give the same answers: the same
    candidate and the duration within 1e-9 s (the refinement's own tolerance is 1e-9 on the
    scaled goal residual), on 15 pairs of the 6.7 protocol."""
    from resarm_drake.steering.pairs import reachable_pairs
    import resarm_drake as rd
    arm = arms["ra2"]
    steer = rd.make_steering(arm, "bang-bang", enforce_limits=False)
    assert steer._P_screen is not steer.fast.P and len(steer._P_screen) > len(steer.fast.P)
    tabled = steer._P_screen
    for x0, xg, _T in reachable_pairs(arm, 15, 0.1, seed=21):
        steer._P_screen = tabled
        a = steer(x0, xg)
        steer._P_screen = steer.fast.P
        b = steer(x0, xg)
        assert a.success and b.success
        assert (a.info["signs"], a.info["switches"]) == (b.info["signs"], b.info["switches"])
        assert abs(a.duration - b.duration) < 1e-9
