"""Two-dof arm: the compiled integrator, its gradients, and the three-switch steering."""

import math

import numpy as np
import pytest

from resarm_drake.arms.fast import FastArm
from resarm_drake.arms.simulate import resimulate
from resarm_drake.motion import classify_motion
from resarm_drake.steering import make_steering
from resarm_drake.steering.bang_bang_two_dof import candidate_sequences
from resarm_drake.steering.pairs import reachable_pairs
from resarm_drake.steering.verify import verify

import resarm_drake as rd

#: The compiled RK4 (h <= 1 ms, events located) against DOP853 at rtol 1e-11 on
#: the plant.  Measured on 30 random cases: 1.4e-7 at worst (RK4's global error
#: at 1 ms over up to 0.8 s of motion at up to 20 rad/s); the bound leaves 7x.
INTEGRATOR_TOL = 1e-6
#: Central differences at eps = 1e-6 s have truncation + rounding error ~1e-8
#: relative here; measured agreement 1e-7.
GRADIENT_RTOL = 1e-5


def _random_case(arm, rng, k):
    x0 = np.r_[rng.uniform(arm.joint_lower, arm.joint_upper), rng.uniform(-5, 5, 2)]
    if k % 3 == 0:
        x0[2:] = 0.0  # start at rest: exercises the coupled sticking rule and breakaway
    if k % 4 == 1:
        torques = rng.uniform(-1, 1, (4, 2)) * arm.torque_limits
    else:
        torques = rng.choice([-1.0, 1.0], (4, 2)) * arm.torque_limits
    return x0, torques, rng.uniform(0.0, 0.2, 4)


def test_two_dof_integrator_equals_reference(arms, rng):
    arm = arms["ra2"]
    fast = FastArm(arm.params)
    n_events = 0
    for k in range(12):
        x0, torques, durations = _random_case(arm, rng, k)
        r = fast.simulate_full(x0, torques, durations)
        xf, lo, hi, ne = r.xf, r.qmin, r.qmax, r.n_events
        sim = resimulate(arm, x0, list(zip(torques, durations)))
        np.testing.assert_allclose(xf, sim.final_state, atol=INTEGRATOR_TOL, rtol=0)
        assert ne == len(sim.events), f"case {k}: friction events differ"
        assert r.forced_steps == 0
        n_events += ne
        # extrema are taken at the RK4 steps (<= 1 ms apart): within w_max * h of the truth
        assert np.all(lo >= sim.q_min - 20 * 1e-3) and np.all(hi <= sim.q_max + 20 * 1e-3)
    assert n_events > 0  # the cases did exercise the friction switches


@pytest.mark.parametrize("h", [2e-3, 1e-3, 1e-4])
def test_slip_from_rest_that_returns_to_rest_within_a_step(arms, h):
    """An axis stops, slips back from rest for about 35 us, and stops again, all inside one
    RK4 step (a short-moving pair of bench_steering_kinds, seed 0).  Its slip starts on its
    own event surface (speed 0), so the event is the later return to zero; locating it at
    once gave 50 zero-length events and a step taken in the wrong mode (2.5e-6 off the
    goal).  At every step size the friction events are DOP853's and the end state agrees
    to INTEGRATOR_TOL."""
    arm = arms["ra2"]
    x0 = np.array([-0.8776400841925818, 0.42674113590382845, -0.38244537219764396,
                   -7.177042774441928])
    t1, t2 = arm.torque_limits
    torques = np.array([[t1, -t2], [-t1, -t2], [-t1, t2], [t1, t2]])
    durations = np.array([0.0037459, 0.0429818, 0.0046146, 0.0469709])
    r = FastArm(arm.params).simulate_full(x0, torques, durations, h_max=h)
    sim = resimulate(arm, x0, list(zip(torques, durations)))
    assert r.n_events == len(sim.events) == 2 and r.forced_steps == 0
    np.testing.assert_allclose(r.xf, sim.final_state, atol=INTEGRATOR_TOL, rtol=0)


def test_two_dof_duration_gradients(arms, rng):
    arm = arms["ra2"]
    fast = FastArm(arm.params)
    eps = 1e-6
    for k in range(6):
        x0, torques, durations = _random_case(arm, rng, k)
        xf, grad, *_ = fast.simulate_full(x0, torques, durations)
        fd = np.zeros((4, 4))
        for i in range(4):
            dp, dm = durations.copy(), durations.copy()
            dp[i] += eps
            dm[i] -= eps
            fd[:, i] = (fast.simulate_full(x0, torques, dp)[0]
                        - fast.simulate_full(x0, torques, dm)[0]) / (2 * eps)
        scale = max(1.0, np.abs(fd).max())
        np.testing.assert_allclose(grad, fd, atol=GRADIENT_RTOL * scale, rtol=0)


def test_thirty_two_candidates():
    c = candidate_sequences(np.array([1.0, 2.0]))
    assert len(c) == 32
    assert len({(s, w) for s, w, _ in c}) == 32
    for signs, switches, tq in c:
        assert tq.shape == (4, 2)
        assert np.all(np.abs(tq) == [1.0, 2.0])
        for k, motor in enumerate(switches):  # each switch flips exactly the named motor
            flipped = np.flatnonzero(tq[k] != tq[k + 1])
            assert flipped.tolist() == [int(motor) - 1]


@pytest.fixture(scope="module")
def default_all(arms):
    arm = arms["ra2"]
    steer = make_steering(arm, "bang-bang", all_optima=True, multistart=16)
    return arm, steer, steer(arm.default_start, arm.default_goal)


def test_ra2_default_push_and_pull(default_all):
    arm, steer, res = default_all
    assert res.success
    check = verify(arm, res)
    assert check.verified, check  # goal within 1e-6 on the plant, joint limits respected
    assert classify_motion(res.times, res.states) == "push"
    optima = res.info["local_optima"]
    motions = []
    for cand in optima:
        r = steer.candidate_result(arm.default_start, arm.default_goal, cand)
        assert verify(arm, r).verified
        motions.append((r.duration, classify_motion(r.times, r.states)))
    kinds = [m for _, m in motions]
    assert "push" in kinds and "pull" in kinds
    # thesis 6.3.3: the push motion is the faster one
    best_push = min(d for d, m in motions if m == "push")
    best_pull = min(d for d, m in motions if m == "pull")
    assert best_push < best_pull


def test_ra2_random_pairs_reach_goal_within_limits(arms):
    arm = arms["ra2"]
    steer = make_steering(arm, "bang-bang")
    pairs = reachable_pairs(arm, 6, max_interval=0.01, seed=3, within_limits=True)
    n_ok = 0
    for x0, xg, _T in pairs:
        res = steer(x0, xg)
        if not res.success:
            continue
        n_ok += 1
        check = verify(arm, res)
        assert check.verified, (x0, xg, check)
    assert n_ok >= 3  # 0.2 s pairs: the thesis found 82 % (Fig. 6.15)


def test_ra2_without_limit_check_reaches_every_pair(arms):
    """Thesis 6.7: without the joint limits the three-switch steering found every pair."""
    arm = arms["ra2"]
    steer = make_steering(arm, "bang-bang", enforce_limits=False)
    for x0, xg, _T in reachable_pairs(arm, 5, max_interval=0.1, seed=11):
        res = steer(x0, xg)
        assert res.success
        sim = resimulate(arm, x0, res.segments)
        d = (sim.final_state - xg) * [1, 1, 0.1, 0.1]
        assert np.sqrt(d @ d) <= steer.goal_tolerance


def test_limits_in_program_respects_limits(arms, tmp_path):
    import dataclasses

    from resarm_drake.arms.armfile import ARMS, dump_arm
    # the joint limits in the program; the speeds left free (a copy of ra2 whose top speeds
    # are ten times its own: the two-dof steering has no hold at a top speed)
    wide = dataclasses.replace(ARMS["ra2"], name="ra2-fast-motors", velocity_limits=tuple(
        (10 * lo, 10 * hi) for lo, hi in ARMS["ra2"].velocity_limits))
    arm = rd.load_arm(str(dump_arm(wide, tmp_path / "ra2-fast-motors.yaml")))
    steer = make_steering(arm, "bang-bang", limits_in_program=True)
    # the pairs are the ends of random controls that stay within the limits: each has a
    # solution, and the three of seed 4 are all found
    for x0, xg, T in reachable_pairs(arms["ra2"], 3, max_interval=0.025, seed=4,
                                     within_limits=True):
        res = steer(x0, xg)
        assert res.success, res.status
        chk = verify(arm, res)
        assert chk.verified and chk.within_joint_limits
        assert res.duration <= T + 1e-9  # no slower than the controls that made the pair


def test_classify_motion_on_synthetic_paths():
    t = np.linspace(0, 1, 11)
    th1 = np.linspace(-0.88, 0.88, 11)
    bump = np.sin(np.pi * t)
    push = np.c_[th1, bump, np.zeros(11), np.zeros(11)]
    pull = np.c_[th1, -bump, np.zeros(11), np.zeros(11)]
    assert classify_motion(t, push) == "push"
    assert classify_motion(t, pull) == "pull"
    assert classify_motion(t, pull[::-1]) == "push"  # moving back with theta2 < 0 leads


def test_forward_kinematics_matches_drake_frames(arms):
    """Elbow and end effector (eqs. 6.10-6.13) equal the plant's link frames."""
    arm = arms["ra2"]
    plant = arm.plant
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(arm.joint_lower, arm.joint_upper)
        plant.SetPositions(ctx, q)
        pts = arm.link_points(q)
        elbow = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("link2")).translation()
        tip = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("link2")).multiply([0.4, 0, 0])
        np.testing.assert_allclose(pts[1], elbow[:2], atol=1e-12)
        np.testing.assert_allclose(pts[2], tip[:2], atol=1e-12)
        l1, l2 = 0.4, 0.4
        np.testing.assert_allclose(pts[2], [l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]),
                                            l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])],
                                   atol=1e-12)


def test_compiled_newton_refinement_matches_the_snopt_programs():
    """The screened candidates refined by compiled Newton (the default) reach the same optima
    as the thesis's SNOPT programs from the same screened points; both are re-simulated."""
    from resarm_drake.steering.pairs import reachable_pairs
    from resarm_drake.steering.verify import check_segments
    arm = rd.load_arm("ra2")
    newton = rd.make_steering(arm, "bang-bang", enforce_limits=False)
    snopt = rd.make_steering(arm, "bang-bang", enforce_limits=False, newton=False)
    n = 0
    for x0, xg, _T in reachable_pairs(arm, 15, 0.1, seed=21):
        a, b = newton(x0, xg), snopt(x0, xg)
        assert a.success == b.success
        if not a.success:
            continue
        n += 1
        # both solve W (x(t) - goal) = 0 to 1e-9 from the same start: the same root
        assert abs(a.duration - b.duration) < 1e-6
        # joint limits are not enforced here (the 6.7 comparison): the goal is what is checked
        assert check_segments(arm, x0, xg, a.segments).resim_goal_error <= newton.goal_tolerance
        assert all(c["solver_status"] == "compiled Newton" for c in a.info["candidates"])
    assert n >= 12


def test_screen_survives_a_simulation_that_blows_up():
    """A start spinning at 11 rad/s under full torque spins up to ~200 rad/s within 2 s
    (no joint limits in the compiled model); the screen's 20 ms RK4 steps then diverge to
    NaN.  The screen gives that candidate up (infinite residual) instead of raising from
    ``np.linalg.solve``, and a steering call whose guesses lead there still answers."""
    from resarm_drake.arms.fast import simulate_2dof
    from resarm_drake.steering import bang_bang_two_dof as bb
    arm = rd.load_arm("ra2")
    st = make_steering(arm, "bang-bang", enforce_limits=False)
    x0 = np.array([0.4098969, -1.38185652, 11.324098, 5.13452341])
    xg = np.array([0.0653789, 1.54820463, -0.3235096, -0.7216539])
    t = np.full(4, 0.5)
    index = next(i for i, c in enumerate(st.candidates) if (c[0], c[1]) == ("-+", "111"))
    tq = st._cand_torques[index]
    # the premise: the coarse simulation is not finite here, the fine one is
    assert not np.all(np.isfinite(simulate_2dof(x0, tq, t, st.fast.P, bb.SCREEN_H, False).xf))
    assert np.all(np.isfinite(simulate_2dof(x0, tq, t, st.fast.P, 1e-3, False).xf))
    tv, rn, _it, _h, _s = bb.screen_newton(x0, xg, tq, t, st.fast.P, bb.SCREEN_H, st.scale,
                                           1.0, 25, 1e-5, False, bb.SCREEN_ABORT[0],
                                           bb.SCREEN_ABORT[1], bb.SCREEN_MAX_STEP, np.inf)
    assert rn == np.inf and np.array_equal(tv, t)
    starts = st._screen(x0, xg, [t])  # all 32 candidates from that guess, over both cores
    assert all(np.all(np.isfinite(g)) for _i, g in starts)


def test_coarse_event_location_errs_less_than_the_screen_step(arms, rng):
    """``coarse_events`` (the screen's first iterations) places friction events by the
    Hermite interpolant instead of locating them: on random bang-bang candidates from
    random states its end states differ from the exact location's by less than the
    screen's 20 ms RK4 steps differ from the integrator's 1 ms ones (the screened point
    is refined at 1 ms anyway); the default stays exact."""
    from resarm_drake.arms.fast import simulate_2dof
    from resarm_drake.steering.bang_bang_two_dof import SCREEN_H
    arm = arms["ra2"]
    P = FastArm(arm.params).P
    cands = np.array([c[2] for c in candidate_sequences(np.asarray(arm.torque_limits))])
    lo = np.r_[arm.joint_lower, arm.velocity_lower]
    hi = np.r_[arm.joint_upper, arm.velocity_upper]
    coarse_err, step_err, events = [], [], 0
    for k in range(400):
        x0 = rng.uniform(lo, hi)
        if k % 2:
            x0[2:] = 0.0  # from rest: sticking and slip-from-rest events
        tq = cands[rng.integers(len(cands))]
        t = rng.uniform(0.0, 0.2, 4)
        exact = simulate_2dof(x0, tq, t, P, SCREEN_H, False)
        coarse = simulate_2dof(x0, tq, t, P, SCREEN_H, False, False, True, True)
        fine = simulate_2dof(x0, tq, t, P, 1e-3, False)
        events += exact.n_events
        coarse_err.append(np.max(np.abs(coarse.xf - exact.xf)))
        step_err.append(np.max(np.abs(exact.xf - fine.xf)))
    assert events > 400  # the premise: events happen on most of these trajectories
    assert np.percentile(coarse_err, 90) < np.percentile(step_err, 90)
    assert np.median(coarse_err) < np.median(step_err)


def test_coarse_screen_iterations_keep_the_answers(monkeypatch):
    """The screen's coarse first iterations (the default) give the same answers as an
    exact screen on reachable pairs of the 6.7 protocol, each re-simulated."""
    from resarm_drake.steering import bang_bang_two_dof as bb
    from resarm_drake.steering.verify import check_segments
    arm = rd.load_arm("ra2")
    st = make_steering(arm, "bang-bang", enforce_limits=False)
    assert bb.SCREEN_COARSE_ITERATIONS > 0
    pairs = reachable_pairs(arm, 12, 0.1, seed=33)
    coarse = [st(x0, xg) for x0, xg, _T in pairs]
    monkeypatch.setattr(bb, "SCREEN_COARSE_ITERATIONS", 0)
    exact = [st(x0, xg) for x0, xg, _T in pairs]
    for (x0, xg, _T), a, b in zip(pairs, coarse, exact):
        assert a.success and b.success
        # both refine to 1e-9 at the integrator's full accuracy: the same root
        assert abs(a.duration - b.duration) < 1e-6
        assert check_segments(arm, x0, xg, a.segments).resim_goal_error <= st.goal_tolerance


def test_coarse_screen_steps_hand_over_to_the_screen_step():
    """The primary screens' first iterations step SCREEN_H_COARSE; a candidate converges on
    SCREEN_H's model only.  Every converged candidate's residual is that of an exact
    SCREEN_H simulation at its durations, and a start that already meets the tolerance on
    the coarse model is simulated again on the fine one before it counts (the hand-over)."""
    from resarm_drake.arms.fast import simulate_2dof
    from resarm_drake.steering import bang_bang_two_dof as bb
    arm = rd.load_arm("ra2")
    st = make_steering(arm, "bang-bang", enforce_limits=False)
    assert bb.SCREEN_H_COARSE > bb.SCREEN_H and bb.SCREEN_COARSE_ITERATIONS > 0
    P = st._P_screen
    args = (P, bb.SCREEN_H, st.scale, bb.T_SEGMENT_MAX, bb.SCREEN_ITERATIONS)

    def residual(x0, xg, tq, tv, h, coarse):
        # the screen's own formula, summed in the same order: its bits can be compared
        # exactly (np.linalg.norm sums otherwise, and may differ in the last bit)
        sim = simulate_2dof(x0, tq, tv, P, h, False, False, True, coarse)
        r = st.scale * (sim.xf - xg)
        return math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3])

    converged = 0
    for x0, xg, _T in reachable_pairs(arm, 4, 0.1, seed=5):
        g = st.guesses(x0, xg)[0]
        for tq in st._cand_torques:
            tv, rn, _it, _h, _s = bb.screen_newton(
                x0, xg, tq, g, *args, bb.SCREEN_TOLERANCE * 1e-2, False, bb.SCREEN_ABORT[0],
                bb.SCREEN_ABORT[1], bb.SCREEN_MAX_STEP, np.inf, bb.SCREEN_COARSE_ITERATIONS,
                False, bb.SCREEN_H_COARSE)
            if rn <= bb.SCREEN_TOLERANCE * 1e-2:
                converged += 1
                # the same simulation as the iteration's last: equal bits
                assert rn == residual(x0, xg, tq, tv, bb.SCREEN_H, False)
        # the hand-over: a tolerance that the coarse start already meets
        tq = st._cand_torques[0]
        coarse = residual(x0, xg, tq, g, bb.SCREEN_H_COARSE, True)
        fine = residual(x0, xg, tq, g, bb.SCREEN_H, False)
        assert coarse != fine  # the premise: the two models differ here
        tv, rn, it, _h, _s = bb.screen_newton(
            x0, xg, tq, g, *args, 2.0 * max(coarse, fine), False, bb.SCREEN_ABORT[0],
            bb.SCREEN_ABORT[1], bb.SCREEN_MAX_STEP, np.inf, bb.SCREEN_COARSE_ITERATIONS,
            False, bb.SCREEN_H_COARSE)
        assert it == 0 and np.array_equal(tv, g) and rn == fine
    assert converged >= 4  # the premise: each pair has a root among the candidates


def test_fallback_guesses_one_at_a_time_lose_no_answer():
    """The fallback guesses screened one at a time, each later one capped at the answer
    so far (the default), answer the 6.7 pairs that need the fallback as fast as one
    screen of all eight guesses does, each answer re-simulated to the goal."""
    from resarm_drake.steering.verify import check_segments
    arm = rd.load_arm("ra2")
    # without the long guess, which screens before the fallbacks (its own tests are below)
    seq = make_steering(arm, "bang-bang", enforce_limits=False, fallback_snopt=False,
                        long_guess=0.0)
    together = make_steering(arm, "bang-bang", enforce_limits=False, fallback_snopt=False,
                             long_guess=0.0)
    together._fallback_sequential = False
    assert seq._fallback_sequential
    # seed 3, pairs 20 and 21 of the 6.7 protocol: no primary guess answers them (measured;
    # the only two among its first 60 pairs since the screen's coarse 40 ms iterations, which
    # answer pair 23 from a primary guess); the test checks that premise on each
    pairs = reachable_pairs(arm, 22, 0.1, seed=3)
    for j in (20, 21):
        x0, xg, _T = pairs[j]
        a, b = seq(x0, xg), together(x0, xg)
        n_primary = len(seq.guesses(x0, xg))
        assert len(a.info["stages"]) > n_primary and a.info["stages"][n_primary] == "fallbackx1"
        assert len(b.info["stages"]) == n_primary + 1 and b.info["stages"][-1] == "fallbackx8"
        assert a.success and b.success
        # the same root refined to 1e-9, or a faster one from a capped later guess
        assert a.duration <= b.duration + 1e-6
        assert check_segments(arm, x0, xg, a.segments).resim_goal_error <= seq.goal_tolerance


def test_long_guess_answers_a_pair_that_no_primary_guess_answers():
    """A far pair that neither primary guess answers: the long guess answers it, re-simulated
    to the goal, and the call ends there; without the long guess the fallback guesses run
    (the premise) and answer it with the same root."""
    from resarm_drake.planning.presets import REGION_RA2
    from resarm_drake.steering import bang_bang_two_dof as bb
    from resarm_drake.steering.verify import check_segments
    arm = rd.load_arm("ra2")
    on = make_steering(arm, "bang-bang", enforce_limits=False, fallback_snopt=False)
    off = make_steering(arm, "bang-bang", enforce_limits=False, fallback_snopt=False,
                        long_guess=0.0)
    assert on.long_guess == bb.LONG_GUESS > 0.0
    # pair 11 of these draws (start, goal, start, goal, ...) in the planner's region: the
    # only one of the first 40 that the long guess answers (measured)
    lo, hi = (np.array(b) for b in REGION_RA2)
    rng = np.random.default_rng(7)
    for _ in range(12):
        x0, xg = rng.uniform(lo, hi), rng.uniform(lo, hi)
    a, b = on(x0, xg), off(x0, xg)
    n_primary = len(on.guesses(x0, xg))
    assert a.success and a.info["stages"] == ["screenx1"] * n_primary + ["longx1"]
    assert check_segments(arm, x0, xg, a.segments).resim_goal_error <= on.goal_tolerance
    assert b.success and b.info["stages"][:n_primary + 1] == ["screenx1"] * n_primary + [
        "fallbackx1"]
    assert (a.info["signs"], a.info["switches"]) == (b.info["signs"], b.info["switches"])
    # the same root, each refined by compiled Newton to the program's 1e-9 tolerance
    assert abs(a.duration - b.duration) <= 1e-6


def test_long_guess_only_where_the_primary_guesses_find_nothing():
    """Pairs that a primary guess answers never screen the long guess: the same answer, bit
    for bit, as without it.  Within a caller's budget the long guess is scaled to fit it and
    dropped where it then coincides with a primary guess; a planner has none."""
    from resarm_drake.errors import ParameterError
    from resarm_drake.steering import bang_bang_two_dof as bb
    from resarm_drake.steering import planner_steering
    arm = rd.load_arm("ra2")
    on = make_steering(arm, "bang-bang", enforce_limits=False)
    off = make_steering(arm, "bang-bang", enforce_limits=False, long_guess=0.0)
    for x0, xg, _T in reachable_pairs(arm, 6, 0.1, seed=5):
        a, b = on(x0, xg), off(x0, xg)
        assert a.success and "longx1" not in a.info["stages"]
        assert a.info["stages"] == b.info["stages"] and a.duration == b.duration
    # a budget of 0.3 s: the thesis guess (0.4 s) and the long one (0.6 s) both scale to it
    assert len(on.guesses(None, None, 0.3)) == 1
    assert on._long_guesses(on.guesses(None, None, 0.3), 0.3) == []
    long_within = on._long_guesses(on.guesses(None, None, 0.5), 0.5)
    assert len(long_within) == 1 and abs(long_within[0].sum() - (0.5 + bb.BUDGET_SLACK)) < 1e-12
    assert off._long_guesses(off.guesses(None, None, 0.5), 0.5) == []
    assert planner_steering(arm, "bang-bang").long_guess == 0.0
    for bad in (float("nan"), -0.1, bb.T_SEGMENT_MAX + 0.1):
        with pytest.raises(ParameterError):
            make_steering(arm, "bang-bang", long_guess=bad)


def test_answer_trajectory_is_the_checked_simulation_bit_for_bit():
    """The bang-bang steering hands its check's recorded simulation to the result instead
    of simulating again: samples, switch states and end state are those of a fresh
    recorded simulation of the answer's controls, bit for bit (with and without Phi
    the integrator takes the same steps)."""
    arm = rd.load_arm("ra2")
    st = make_steering(arm, "bang-bang", enforce_limits=False)
    pairs = reachable_pairs(arm, 6, 0.1, seed=8) + [(arm.default_start, arm.default_goal, 0.0)]
    for x0, xg, _T in pairs:
        res = st(x0, xg)
        assert res.success
        tq = np.array([s[0] for s in res.segments])
        du = np.array([s[1] for s in res.segments])
        fresh = st.simulate(x0, tq, du, record=True)
        assert np.array_equal(res.final_state, fresh.xf)
        assert np.array_equal(res.times, fresh.times) and np.array_equal(res.states, fresh.states)
        assert np.array_equal(np.array(res.info["switch_states"]), fresh.segment_ends[:-1])


#: Connection attempts of a seed-0 ra2 planner run (60 iterations) in which a screened point
#: lay on a segment's zero bound and its refinement did not converge: (from, to, budget).
ZERO_BOUND_CALLS = [
    ([-0.88, 0.0, 0.0, 0.0],
     [-0.010417394033212981, 1.5302484871866076, 7.176377117527721, -4.043948975503933], None),
    ([-0.010417394032927654, 1.5302484871862128, 7.1763771175347015, -4.043948975516166],
     [0.88, 0.0, 0.0, 0.0], 0.21223138722846574),
    ([-0.8873113498446668, 0.5296845323928728, 0.3683357296428996, 9.699419813006903],
     [-0.7130366433841184, 1.3965203296608175, 4.703403500492173, 8.329743372621898],
     0.20766127134772855),
]


def test_no_snopt_program_from_a_screened_point_on_a_zero_bound():
    """A screened point with a zero-length segment whose refinement fails does not go on
    to SNOPT (the default); with SNOPT from such points (as before) the programs run and
    are infeasible, and every call gives the same answer either way."""
    from resarm_drake.steering import planner_steering
    from resarm_drake.steering import bang_bang_two_dof as bb
    from resarm_drake.steering.verify import check_segments
    arm = rd.load_arm("ra2")
    st = planner_steering(arm, "bang-bang")
    assert not bb.SNOPT_FROM_ZERO_BOUND and not st._snopt_from_zero_bound
    answered = 0
    for x0, xg, budget in ZERO_BOUND_CALLS:
        new = st(x0, xg, max_duration=budget)
        st._snopt_from_zero_bound = True
        try:
            old = st(x0, xg, max_duration=budget)
        finally:
            st._snopt_from_zero_bound = False
        skipped = [c for c in new.info["candidates"] if "zero bound" in c["solver_status"]]
        assert skipped and all(not c["reached"] for c in skipped)
        by_seq = {(c["signs"], c["switches"]): c for c in old.info["candidates"]}
        for c in skipped:  # the same candidates went to SNOPT before, and it found nothing
            o = by_seq[(c["signs"], c["switches"])]
            assert o["solver_status"].startswith("SolutionResult.") and not o["reached"]
        assert new.success == old.success and new.status == old.status
        if new.success:
            answered += 1
            assert new.duration == old.duration
            assert check_segments(arm, np.array(x0), np.array(xg),
                                  new.segments).resim_goal_error <= st.goal_tolerance
    assert answered >= 1  # the comparison of answers is exercised, not only of failures
