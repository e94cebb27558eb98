"""Steering functions: thesis optima, agreement across methods, re-simulation of every answer."""

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.steering import GOAL_TOLERANCE, SteerStatus, goal_distance
from resarm_drake.steering.verify import verify
from conftest import random_states
from reference import LINEAR1, RA1, reference_steer

DEFAULT = ([-0.88, 0.0], [0.88, 0.0])


def _check_returned(arm, res):
    """Every returned trajectory re-simulates (DOP853 on the plant) to its goal within tolerance."""
    assert res.goal_error <= GOAL_TOLERANCE
    check = verify(arm, res)
    assert check.verified, check
    assert check.resim_goal_error <= GOAL_TOLERANCE
    assert res.duration == pytest.approx(sum(d for _, d in res.segments), rel=1e-12)
    assert np.all(np.abs(res.torques) <= arm.torque_limits + 1e-12)


def test_linear1_default_optimum(arms):
    arm = arms["linear1"]
    res = rd.make_steering(arm, "analytic")(*DEFAULT)
    assert res.status is SteerStatus.SUCCESS
    # thesis 4.3.4: 0.3353 s (4 digits), switch at theta = 0 (symmetric)
    assert res.duration == pytest.approx(0.3353, abs=5e-5)
    assert res.info["switch_states"][0][0] == pytest.approx(0.0, abs=1e-12)
    assert res.torques[:, 0].tolist() == pytest.approx([3.9933, -3.9933])
    _check_returned(arm, res)


def test_ra1_default_optimum_and_reverse(arms):
    arm = arms["ra1"]
    steer = rd.make_steering(arm, "bang-bang")
    res = steer(*DEFAULT)
    assert res.status is SteerStatus.SUCCESS
    # thesis 5.3.3: 0.3290 s, switch after 0.1832 s near theta = 0.1 rad (4 digits)
    assert res.duration == pytest.approx(0.3290, abs=5e-5)
    # we get 0.18315 s: within one unit of the thesis's last printed digit
    assert res.info["switch_times"][0] == pytest.approx(0.1832, abs=1e-4)
    assert res.info["switch_states"][0][0] == pytest.approx(0.1, abs=0.01)
    _check_returned(arm, res)
    back = steer(DEFAULT[1], DEFAULT[0])
    assert back.duration == pytest.approx(res.duration, abs=1e-9)  # the model is odd-symmetric
    _check_returned(arm, back)


def test_linear1_bang_bang_equals_analytic(arms, rng):
    arm = arms["linear1"]
    num, ana = rd.make_steering(arm, "bang-bang"), rd.make_steering(arm, "analytic")
    states = random_states(arm, rng, 400)
    n_success = 0
    for a, b in zip(states[::2], states[1::2]):
        r1, r2 = num(a, b), ana(a, b)
        if r2.status is SteerStatus.NO_SOLUTION and r1.success:
            # above the top speed the analytic steering has no hold; the numerical one holds
            assert r1.info.get("speed_limited"), r1.info
            assert r1.duration > sum(c["duration"] for c in r2.info["candidates"][:1]) - 1e-9
            continue
        assert r1.status == r2.status, (a, b, r1.info, r2.info)
        if r1.success:
            n_success += 1
            # a goal error within 1e-6 moves the end time by < 1e-6 / (min speed-rate)
            assert r1.duration == pytest.approx(r2.duration, abs=1e-6), (a, b)
    assert n_success > 100


@pytest.mark.slow  # 10-18 s: the default suite stays within minutes
def test_ra1_bang_bang_agrees_with_independent_shooting(arms, rng):
    """Independent thesis-equation model, DOP853 and Brent shooting: within 1e-4 s (issue)."""
    arm = arms["ra1"]
    steer = rd.make_steering(arm, "bang-bang")
    states = random_states(arm, rng, 16)
    agree = 0
    for a, b in zip(states[::2], states[1::2]):
        res = steer(a, b)
        ref = reference_steer(RA1, a, b)
        assert res.success == (ref is not None), (a, b, res.info, ref)
        if res.success:
            agree += 1
            assert res.duration == pytest.approx(ref[0], abs=1e-4)
            assert res.info["sequence"] == list(ref[2])
            _check_returned(arm, res)
    assert agree >= 3


def test_linear1_reference_agrees_with_analytic(arms):
    """The shooting reference itself reproduces the analytic optimum (a check of the check)."""
    ref = reference_steer(LINEAR1, *DEFAULT)
    assert ref[0] == pytest.approx(rd.make_steering(arms["linear1"], "analytic")(*DEFAULT).duration,
                                   abs=1e-9)


@pytest.mark.parametrize("name", ["analytic", "bang-bang"])
def test_joint_limits_make_pairs_infeasible(arms, name):
    """From near the upper limit at full speed the arm cannot stop in time."""
    arm = arms["linear1"]
    res = rd.make_steering(arm, name)([1.0, 12.0], [0.5, 0.0])
    assert res.status is SteerStatus.INFEASIBLE
    assert np.isnan(res.duration) and res.segments == []


def test_ra1_random_pairs_all_reenter_goal(arms, rng):
    arm = arms["ra1"]
    steer = rd.make_steering(arm, "bang-bang")
    states = random_states(arm, rng, 60)
    statuses = []
    for a, b in zip(states[::2], states[1::2]):
        res = steer(a, b)
        statuses.append(res.status)
        assert res.status is not SteerStatus.SOLVER_FAILURE, res.info
        if res.success:
            _check_returned(arm, res)
    assert statuses.count(SteerStatus.SUCCESS) >= 10


def test_approx_analytic_reports_model_error(arms):
    arm = arms["ra1"]
    res = rd.make_steering(arm, "approx-analytic")(*DEFAULT)
    assert res.success
    # the approximate model reaches its goal; the real dynamics miss it by a reported amount
    assert res.goal_error == pytest.approx(0.0, abs=1e-9)
    real = verify(arm, res)
    assert res.info["model_error"] == pytest.approx(real.resim_goal_error, rel=1e-4)
    assert res.info["model_error"] > 1e-3
    # and on the linear arm it is exact
    lin = rd.make_steering(arms["linear1"], "approx-analytic")(*DEFAULT)
    assert lin.info["model_error"] < 1e-9


def test_approx_error_shrinks_with_distance(arms):
    """Constant spring/friction torque is a better model for shorter edges (thesis 5.4.1)."""
    steer = rd.make_steering(arms["ra1"], "approx-analytic")
    errs = [steer([0.2, 3.0], [0.2 + d, 3.0]).info["model_error"] for d in (0.4, 0.1, 0.025)]
    assert errs[0] > errs[1] > errs[2]


def test_bad_input_raises_typed_errors(arms):
    steer = rd.make_steering(arms["ra1"])
    with pytest.raises(rd.InvalidStateError, match="joint limits"):
        steer([2.0, 0.0], [0.0, 0.0])
    with pytest.raises(rd.InvalidStateError, match="needs 2 values"):
        steer([0.0, 0.0, 0.0], [0.0, 0.0])
    with pytest.raises(rd.InvalidStateError, match="non-finite"):
        steer([np.nan, 0.0], [0.0, 0.0])
    with pytest.raises(rd.UnknownArmError, match="unknown arm"):
        rd.load_arm("ra3")
    with pytest.raises(rd.UnknownSteeringError, match="does not apply"):
        rd.make_steering(arms["ra1"], "analytic")
    with pytest.raises(rd.UnknownSteeringError, match="unknown steering"):
        rd.make_steering(arms["ra1"], "magic")


def test_goal_distance_is_eq_4_28():
    assert goal_distance([0.0, 0.0], [0.3, 4.0]) == pytest.approx(np.hypot(0.3, 0.4))


def test_ipopt_gives_the_same_optimum(arms):
    arm = arms["ra1"]
    snopt = rd.make_steering(arm, "bang-bang")(*DEFAULT)
    ipopt = rd.make_steering(arm, "bang-bang", solver="ipopt")(*DEFAULT)
    assert ipopt.success
    assert ipopt.duration == pytest.approx(snopt.duration, abs=1e-7)


def test_one_dof_newton_refinement_matches_the_snopt_program():
    """ra1: the switch-point guess refined by compiled Newton (default) reaches the program's
    root: the same feasibility on 150 random pairs and the same durations to 1e-6 s."""
    import resarm_drake as rd
    from resarm_drake.steering.pairs import reachable_pairs
    arm = rd.load_arm("ra1")
    newton = rd.make_steering(arm, "bang-bang")
    snopt = rd.make_steering(arm, "bang-bang", newton=False)
    solved = 0
    for x0, xg, _T in reachable_pairs(arm, 150, 0.1, seed=8):
        a, b = newton(x0, xg), snopt(x0, xg)
        assert a.success == b.success
        if a.success:
            solved += 1
            assert abs(a.duration - b.duration) < 1e-6 and a.goal_error <= newton.goal_tolerance
    assert solved >= 120
    assert abs(newton(arm.default_start, arm.default_goal).duration
               - snopt(arm.default_start, arm.default_goal).duration) < 1e-9


def test_pd_tracker_follows_the_optimum_and_its_torques_are_the_arm_s(arms):
    """The PD tracker (thesis 5.4.2) on set points taken from ra1's exact optimum: it reaches
    the goal angle, its torques stay within Tmax, and its motion is what the plant does
    under those torques (DOP853 re-simulation of the tracker's piecewise-constant torques;
    the tracker's RK4 at dt is accurate to ~1e-11 on this path, which never stops; it has
    no event location, so a path with a friction switch would need a looser bound)."""
    from resarm_drake.arms.simulate import resimulate
    from resarm_drake.steering.tracker import track_path

    arm = arms["ra1"]
    opt = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    idx = np.linspace(0, len(opt.times) - 1, 12).round().astype(int)
    dt = 5e-4
    # Kp = 5 against Coulomb friction holds the link about 15 mrad short of the goal (the
    # thesis gains): it arrives within 20 mrad
    tr = track_path(arm, opt.states[idx], opt.times[idx], dt=dt, arrival_tolerance=0.02)
    assert tr.duration is not None
    assert tr.duration <= opt.duration + 0.2  # within the tracker's extra time
    assert abs(tr.final_state[0] - arm.default_goal[0]) <= 0.02
    tmax = arm.torque_limits[0]
    assert np.all(np.abs(tr.torques) <= tmax) and np.any(np.abs(tr.torques) == tmax)
    sim = resimulate(arm, arm.default_start, [([u], dt) for u in tr.torques])
    TRACK_TOL = 1e-8  # measured 1.5e-11: this path has no friction switch
    np.testing.assert_allclose(sim.final_state, tr.final_state, atol=TRACK_TOL)
    # held at the goal afterwards: the same arrival, the same motion up to it, and the
    # tracking goes on to the end of the extra time
    held = track_path(arm, opt.states[idx], opt.times[idx], dt=dt, arrival_tolerance=0.02,
                      stop_at_goal=False)
    assert held.duration == tr.duration
    n = len(tr.times)
    np.testing.assert_array_equal(held.states[:n], tr.states)
    assert held.times[-1] >= opt.times[idx][-1] + 0.2 - dt > tr.times[-1]


def test_piecewise_linear_hold_and_piecewise_constant_steering(arms):
    """The thesis 6.7 comparison steering: a PWL control is held at the midpoints of its
    sub-intervals, and PWC direct shooting reaches a goal that a piecewise-constant control
    reaches, with its answer verified by the independent re-simulation."""
    from resarm_drake.steering.direct import PWL_HOLD, PiecewiseControlSteering
    from resarm_drake.steering.verify import check_segments

    arm = arms["ra2"]
    pwl = PiecewiseControlSteering(arm, "linear", intervals=3, h=0.01)
    u = np.array([[0.0, 1.0], [1.0, 3.0], [-1.0, 3.0]])
    tq, du = pwl.segments_of(np.r_[u.reshape(-1), 0.05])
    assert tq.shape == (2 * PWL_HOLD, 2) and np.allclose(du, 0.05 / PWL_HOLD)
    np.testing.assert_allclose(tq[0], u[0] + (u[1] - u[0]) * 0.5 / PWL_HOLD)
    np.testing.assert_allclose(tq[-1], u[1] + (u[2] - u[1]) * (PWL_HOLD - 0.5) / PWL_HOLD)
    pwc = PiecewiseControlSteering(arm, "constant", h=0.01)  # the thesis's coarse step
    rng = np.random.default_rng(3)
    x0 = np.r_[0.2, -0.3, 1.0, -1.0]
    u = rng.uniform(-1, 1, (10, 2)) * arm.torque_limits
    goal = pwc.simulate(x0, u, np.full(10, 0.04)).xf
    res = pwc(x0, goal)
    assert res.success, res.status
    assert 0.1 <= res.duration <= 2.0 and len(res.segments) == 10
    # RK4 at 10 ms against DOP853: measured 3.3e-7, within the steering's own tolerance
    chk = check_segments(arm, x0, goal, res.segments, tolerance=pwc.goal_tolerance)
    assert chk.resim_goal_error <= pwc.goal_tolerance, chk.resim_goal_error


def test_a_grazing_friction_event_is_confirmed_at_fine_steps(arms):
    """A path whose first axis comes back to rest for about 1 ms (its speed touching zero between
    two 10 ms steps, 50.5 ms in) is verified: the 10 ms re-simulation steps over that event
    and misses the goal, so the verdict is confirmed at 1 ms before it is given.  A path that
    does miss the goal is still not verified."""
    from resarm_drake.arms.simulate import resimulate
    from resarm_drake.steering.pairs import reachable_pairs
    from resarm_drake.steering.verify import RESIM_STEP, RESIM_STEP_FINE, check_segments
    arm = arms["ra2"]
    # the pair (found among 600 pairs starting at up to 12 rad/s) and the bang-bang steering's
    # answer to it
    x0, goal, _ = reachable_pairs(arm, 45, 0.04, seed=0, start_speed=12.0)[44]
    t1, t2 = arm.torque_limits
    segments = [(np.array([t1, t2]), 0.14188415378344765),
                (np.array([t1, -t2]), 0.026014718525273182),
                (np.array([-t1, -t2]), 0.03802469806794474),
                (np.array([-t1, t2]), 0.05127890662787258)]
    # the premise: at 10 ms steps the event is missed and the end is off the goal
    coarse = resimulate(arm, x0, segments, max_step=RESIM_STEP)
    assert goal_distance(coarse.final_state, goal) > 1e-6
    assert not any(abs(t - 0.0505) < 1e-3 for t, _j, _k in coarse.events)
    chk = check_segments(arm, x0, goal, segments)
    assert chk.verified and chk.max_step == RESIM_STEP_FINE
    assert chk.resim_goal_error <= 1e-8  # the steering's own integrator: 1.8e-10
    assert any(abs(t - 0.0505) < 1e-3 and kind == "rest" for t, _j, kind in chk.simulation.events)
    late = segments[:-1] + [(segments[-1][0], segments[-1][1] + 1e-3)]
    miss = check_segments(arm, x0, goal, late)
    assert not miss.verified and miss.max_step == RESIM_STEP_FINE and miss.resim_goal_error > 1e-3


def test_verification_json_form_and_failures(arms):
    """One JSON form of the verdict (no simulation in it); a path that is not there or whose
    re-simulation fails is not verified."""
    import json

    from resarm_drake.files import strict_json
    from resarm_drake.steering.verify import RESIM_STEP, Verification, check_segments
    arm = arms["ra2"]
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    v = verify(arm, res)
    assert v.verified and v.simulation is not None and v.resim_vs_steering < 1e-6
    assert v.max_step == RESIM_STEP  # verified at the first, 10 ms re-simulation
    js = json.loads(strict_json(v.to_json()))
    assert list(js) == list(Verification.JSON_KEYS) and js["verified"] is True
    small = v.without_simulation()
    assert small.simulation is None and small.to_json() == v.to_json() and small == v
    none = verify(arm, rd.SteerResult.failure(rd.SteerStatus.INFEASIBLE, res.x_from, res.x_to))
    assert not none.verified and none.error == "no trajectory"
    assert json.loads(strict_json(none.to_json()))["resim_goal_error"] is None  # inf -> null
    # a torque of the wrong size: the reference integration raises, the verdict says so
    bad = check_segments(arm, res.x_from, res.x_to, [(np.array([np.nan, 0.0]), 0.1)])
    assert not bad.verified and bad.simulation is None and "re-simulation failed" in bad.error


def test_compiled_curve_crossings_give_the_bits_of_the_numpy_version(arms):
    """The one-dof switch-point guesses: the compiled crossings (half of a ra1 call in numpy
    before) equal the numpy reference bit for bit on the traced curves of 150 pairs of each
    of three kinds, both sequences, and on hand-made curves that touch, cross at a sample,
    run apart or turn back."""
    from resarm_drake.steering import bang_bang_one_dof as bb
    from resarm_drake.steering.pairs import reachable_pairs
    arm = arms["ra1"]
    steer = rd.make_steering(arm, "bang-bang")
    lo = float(arm.joint_lower[0]) - bb.GUESS_MARGIN
    hi = float(arm.joint_upper[0]) + bb.GUESS_MARGIN
    wb = 4.0 * float(max(abs(arm.velocity_lower[0]), abs(arm.velocity_upper[0])))
    rng = np.random.default_rng(3)
    pairs = [p[:2] for p in reachable_pairs(arm, 150, 0.1, seed=4)]
    pairs += [p[:2] for p in reachable_pairs(arm, 150, 0.01, seed=5, start_speed=5.0)]
    pairs += [(rng.uniform([-1.2, -8], [1.2, 8]), rng.uniform([-1.2, -8], [1.2, 8]))
              for _ in range(150)]
    cases = []
    for a, b in pairs:
        for seq in steer.sequences:
            u1, u2 = seq[:, 0]
            t1s, x1s = steer.fast.trace(a, u1, h=steer.h_max, t_max=bb.T_SEGMENT_MAX,
                                        theta_bounds=(lo, hi), omega_bound=wb)
            t2s, x2s = steer.fast.trace(b, u2, h=steer.h_max, backward=True,
                                        t_max=bb.T_SEGMENT_MAX, theta_bounds=(lo, hi),
                                        omega_bound=wb)
            cases.append((t1s, x1s, t2s, x2s, np.sign(u1)))
    t = np.linspace(0.0, 1.0, 11)
    line = lambda th, w: np.column_stack([th, w])  # noqa: E731
    cases += [(t, line(t, t), t, line(1.0 - t, t), 1.0),        # cross at a sample (0.5)
              (t, line(t, t), t, line(0.97 - t, t), 1.0),       # cross between samples
              (t, line(t, t), t, line(t, t), 1.0),              # the same curve
              (t, line(t, t), t, line(t + 5e-4, t), 1.0),       # never cross, within 1e-3
              (t, line(t, t), t, line(t + 0.5, t), 1.0),        # apart
              (t, line(t, np.r_[t[:5], t[5:][::-1]]), t, line(t, t), 1.0),  # turns back
              (t, line(t, -t), t, line(1.0 - t, -t), -1.0)]     # the negative direction
    found = 0
    for c in cases:
        ref = bb.curve_crossings_numpy(*c)
        got = bb.curve_crossings(*c)
        assert len(got) == len(ref) and all(
            x == y for p, q in zip(got, ref) for x, y in zip(p, q)), (ref, got)
        found += len(ref)
    assert found > 300  # the cases do have crossings to compare
