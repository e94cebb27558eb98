"""Springs beyond the thesis's envelope: stronger than the motor, and so stiff that one push
cannot cross the barrier between the wells (the arm must pump), and "infeasible" only with
a proof."""

import dataclasses

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.arms.armfile import ARMS, dump_arm
from resarm_drake.steering import GOAL_TOLERANCE, SteerStatus
from resarm_drake.steering.phase_plane import braking_certificate, polyline_crossings
from resarm_drake.steering.verify import verify
from reference import OneDof, reference_steer

DEFAULT = ([-0.88, 0.0], [0.88, 0.0])


def spring_arm(tmp_path, name, k, f0, top_speed=None):
    """The built-in arm ``name`` with the spring's stiffness k [N/m] and pre-stress f0 [N]
    (and every joint's velocity limits +-``top_speed`` [rad/s], else its own)."""
    base = ARMS[name]
    p = dataclasses.replace(base, spring=dataclasses.replace(base.spring, k=k, f0=f0),
                            name=f"{name}-k{k:g}-f{f0:g}")
    if top_speed is not None:
        p = dataclasses.replace(p, velocity_limits=((-top_speed, top_speed),) * p.ndof,
                                name=f"{p.name}-v{top_speed:g}")
    return rd.load_arm(str(dump_arm(p, tmp_path / f"{p.name}.yaml")))


def _verified(arm, res):
    assert res.status is SteerStatus.SUCCESS, res.info.get("candidates")
    check = verify(arm, res)
    assert check.verified and check.resim_goal_error <= GOAL_TOLERANCE, check
    return check


def _brute_crossings(t1, x1, t2, x2):
    """Every crossing of two polylines by testing each pair of segments (numpy, no pruning)."""
    out = []
    for i in range(len(t1) - 1):
        for j in range(len(t2) - 1):
            p, r = x1[i], x1[i + 1] - x1[i]
            q, s = x2[j], x2[j + 1] - x2[j]
            den = r[0] * s[1] - r[1] * s[0]
            if den == 0.0:
                continue
            a = ((q - p)[0] * s[1] - (q - p)[1] * s[0]) / den
            b = ((q - p)[0] * r[1] - (q - p)[1] * r[0]) / den
            if 0.0 <= a < 1.0 and 0.0 <= b < 1.0:
                out.append((t1[i] + a * (t1[i + 1] - t1[i]), t2[j] + b * (t2[j + 1] - t2[j])))
    return sorted(out, key=lambda c: c[0] + c[1])


def test_polyline_crossings_match_a_brute_force_search(rng):
    for _ in range(20):
        n, m = rng.integers(2, 200, size=2)
        x1 = np.cumsum(rng.normal(size=(n, 2)), axis=0)
        x2 = np.cumsum(rng.normal(size=(m, 2)), axis=0)
        t1, t2 = np.cumsum(rng.uniform(0.1, 1, n)), np.cumsum(rng.uniform(0.1, 1, m))
        # omega_scale 1: the brute force tests the curves as they are
        got = polyline_crossings(t1, x1, t2, x2, omega_scale=1.0)
        want = _brute_crossings(t1, x1, t2, x2)
        assert len(got) == len(want)
        assert np.allclose(np.array(got).reshape(-1, 2), np.array(want).reshape(-1, 2),
                           atol=1e-9)


def test_a_spring_stronger_than_the_motor_gets_its_one_switch_optimum(tmp_path):
    """300 N/m and 9 N: the spring's peak torque (3.60 Nm) beats the motor less friction
    (3.51 Nm), and the forward curve slows under full torque.  Once answered "infeasible"."""
    arm = spring_arm(tmp_path, "ra1", 300.0, 9.0)
    res = rd.make_steering(arm, "bang-bang")(*DEFAULT)
    _verified(arm, res)
    assert len(res.segments) == 2
    # the independent shooting of tests/reference.py (its own model and DOP853, Brent on
    # the switch time), to the two integrations' agreement (about 1e-7 s)
    ref = reference_steer(OneDof(True, 0.4793, 0.0003, k=300.0, f0=9.0), *DEFAULT)
    assert ref is not None
    assert res.duration == pytest.approx(ref[0], abs=1e-6)


@pytest.mark.parametrize("name", ["ra1", "ra2"])
def test_springs_four_times_the_thesis_are_verified(tmp_path, name):
    arm = spring_arm(tmp_path, name, 600.0, 24.0)
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    check = _verified(arm, res)
    assert check.within_velocity_limits


def test_ra1_with_the_4x_spring_is_held_at_its_top_speed(tmp_path):
    """Its unconstrained optimum (0.315023 s) peaks at 14.3 rad/s, above ra1's 12.5: the
    answer keeps every speed within 12.5 and is slower, and within 0.1 % of the phase-plane
    profile's time (the profile is the fastest motion that never turns back, on a grid of
    4001 angles: a lower bound up to its grid's error)."""
    from resarm_drake.steering.phase_plane import monotone_speed_profile, profile_duration
    arm = spring_arm(tmp_path, "ra1", 600.0, 24.0)
    steer = rd.make_steering(arm, "bang-bang")
    res = steer(*DEFAULT)
    check = _verified(arm, res)
    assert check.within_velocity_limits and max(check.peak_speeds) <= 12.5
    assert res.info.get("speed_limited")
    th, om = monotone_speed_profile(steer.fast, *DEFAULT, float(arm.torque_limits[0]), 12.5)
    bound = profile_duration(th, om)
    assert bound * (1 - 1e-4) <= res.duration <= bound * (1 + 1e-3)


@pytest.mark.parametrize("name, top", [("ra1", 8.0), ("linear1", 7.0)])
def test_a_speed_limited_copy_keeps_every_speed_within_its_limit(tmp_path, name, top):
    base = ARMS[name]
    p = dataclasses.replace(base, velocity_limits=((-top, top),), name=f"{name}-v{top:g}")
    arm = rd.load_arm(str(dump_arm(p, tmp_path / f"{p.name}.yaml")))
    free = rd.make_steering(rd.load_arm(name), "bang-bang")(*DEFAULT)
    res = rd.make_steering(arm, "bang-bang")(*DEFAULT)
    check = _verified(arm, res)
    assert max(check.peak_speeds) <= top < np.abs(free.states[:, 1]).max()
    assert res.duration > free.duration


def test_verification_refuses_a_motion_above_the_top_speed(tmp_path, arms):
    """The thesis optimum of ra1 (peak 11.5 rad/s) on a copy whose top speed is 8 rad/s."""
    base = ARMS["ra1"]
    p = dataclasses.replace(base, velocity_limits=((-8.0, 8.0),), name="ra1-v8")
    arm = rd.load_arm(str(dump_arm(p, tmp_path / "ra1-v8.yaml")))
    free = rd.make_steering(arms["ra1"], "bang-bang")(*DEFAULT)
    check = verify(arm, free)
    assert check.resim_goal_error <= GOAL_TOLERANCE and check.within_joint_limits
    assert not check.within_velocity_limits and not check.verified


def test_a_spring_one_push_cannot_cross_is_crossed_by_pumping(tmp_path):
    """6000 N/m, 60 N: neither one-switch sequence reaches the goal within the joint limits
    (its curves leave them); the arm swings back first and crosses with more switches.
    Its motors' top speed is 40 rad/s (the pumped swing passes 27 rad/s)."""
    arm = spring_arm(tmp_path, "ra1", 6000.0, 60.0, top_speed=40.0)
    steer = rd.make_steering(arm, "bang-bang")
    res = steer(*DEFAULT)
    one_switch = res.info["candidates"][:2]
    assert not any(c["reached"] for c in one_switch)
    _verified(arm, res)
    assert res.info.get("multi_switch") and len(res.segments) >= 4
    signs = np.sign(res.torques[:, 0])
    assert np.all(signs[1:] != signs[:-1])  # bang-bang: the torque flips at every switch
    # the step of the compiled integrator follows the spring's stiffness
    assert steer.h_max < 1e-3


def test_infeasible_carries_a_proof_and_the_proof_holds(arms):
    """From 1 rad at 12 rad/s the linear arm cannot stop before its limit (pi/3): the
    braking curve says so, and every constant torque and a random bang-bang sequence
    indeed leave the limits."""
    arm = arms["linear1"]
    steer = rd.make_steering(arm, "bang-bang")
    res = steer([1.0, 12.0], [0.5, 0.0])
    assert res.status is SteerStatus.INFEASIBLE
    cert = res.info["certificate"]
    assert cert["limit_rad"] == pytest.approx(arm.joint_upper[0]) and cert["speed_at_limit"] > 0
    tmax = float(arm.torque_limits[0])
    for u in np.linspace(-tmax, tmax, 9):
        sim = steer.simulate(np.array([1.0, 12.0]), np.array([[u]]), np.array([0.5]))
        assert sim.qmax > arm.joint_upper[0]


def test_no_proof_where_a_motion_exists(arms, rng):
    """The certificate never claims a pair the steering connects (random ra1 pairs)."""
    arm = arms["ra1"]
    steer = rd.make_steering(arm, "bang-bang")
    lo, hi = np.r_[arm.joint_lower, arm.velocity_lower], np.r_[arm.joint_upper, arm.velocity_upper]
    n_connected = 0
    for _ in range(40):
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        res = steer(a, b)
        if res.success:
            n_connected += 1
            assert braking_certificate(steer.fast, a, b, float(arm.torque_limits[0]),
                                       float(arm.joint_lower[0]),
                                       float(arm.joint_upper[0])) is None
    assert n_connected > 0


def _vertical(tmp_path, name="ra1", g=9.81):
    p = dataclasses.replace(ARMS[name], gravity=g, name=f"{name}-vertical")
    return rd.load_arm(str(dump_arm(p, tmp_path / f"{p.name}.yaml")))


def test_a_vertical_one_dof_arm_matches_the_drake_plant_with_gravity(tmp_path):
    """The compiled path's joint torque against Drake's own gravity field (the plant's
    CalcGravityGeneralizedForces) and the closed form -g m lc cos(theta)."""
    from resarm_drake.arms.fast import FastArm
    arm = _vertical(tmp_path)
    fast = FastArm(arm.params)
    flat = FastArm(ARMS["ra1"])
    link = arm.params.links[0]
    for th in np.linspace(-1.0, 1.0, 7):
        drake = float(arm.gravity_forces([th])[0])
        assert drake == pytest.approx(-9.81 * link.mass * link.com_distance * np.cos(th),
                                      rel=1e-12)
        assert fast.spring_torque(th) - flat.spring_torque(th) == pytest.approx(drake, abs=1e-12)


def test_a_vertical_arm_is_steered_and_verified_on_the_plant_with_gravity(tmp_path, arms):
    arm = _vertical(tmp_path)
    steer = rd.make_steering(arm, "bang-bang")
    up, down = steer(*DEFAULT), steer(DEFAULT[1], DEFAULT[0])
    _verified(arm, up)
    _verified(arm, down)
    # gravity (even in theta) breaks the thesis arm's mirror symmetry
    assert abs(up.duration - down.duration) > 1e-3
    # the horizontal arm's optimum does not reach the goal under gravity
    flat = rd.make_steering(arms["ra1"], "bang-bang")(*DEFAULT)
    assert not verify(arm, flat).verified


def _arm_file(tmp_path, name, change):
    """The built-in arm ``name``'s file, changed by ``change(dict)``, its URDF generated."""
    import yaml
    from resarm_drake.arms.armfile import arm_dict
    d = arm_dict(ARMS[name])
    d.pop("urdf")
    change(d)
    path = tmp_path / f"{d['name']}.yaml"
    path.write_text(yaml.safe_dump(d))
    return path


def _compiled_against_plant(arm, states=50, seed=1):
    """The largest difference of the compiled path's accelerations from the plant's, relative
    to the plant's, at random states and torques within the arm's limits."""
    from resarm_drake.arms.fast import FastArm
    fast = FastArm(arm.params)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(states):
        x = np.r_[rng.uniform(arm.joint_lower, arm.joint_upper),
                  rng.uniform(arm.velocity_lower, arm.velocity_upper)]
        tau = rng.uniform(-1.0, 1.0, arm.ndof) * arm.torque_limits
        a_plant = np.asarray(arm.acceleration(x, tau)[0])
        a_fast = np.asarray(fast.acceleration(x, tau)[0])
        worst = max(worst, float(np.max(np.abs(a_plant - a_fast)) / max(1.0, np.max(np.abs(a_plant)))))
    return worst


def test_a_vertical_two_dof_arm_matches_the_drake_plant_with_gravity(tmp_path):
    """Drake's gravity field on the two links against the closed form (angles from the
    horizontal, link 2's relative), and the compiled path against the plant at random states
    (1e-9 relative: the arm file's load check's tolerance)."""
    arm = rd.load_arm(str(_arm_file(tmp_path, "ra2", lambda d: d.update(
        gravity=9.81, name="ra2-vertical"))))
    l1, l2 = arm.params.links
    for q in np.random.default_rng(0).uniform(-1.0, 1.0, (7, 2)):
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        expected = -9.81 * np.array([(l1.mass * l1.com_distance + l2.mass * l1.length) * c1
                                     + l2.mass * l2.com_distance * c12,
                                     l2.mass * l2.com_distance * c12])
        assert np.allclose(arm.gravity_forces(q), expected, rtol=1e-12, atol=1e-12)
    assert _compiled_against_plant(arm) <= 1e-9


def test_a_vertical_two_dof_arm_is_steered_and_verified_on_the_plant(tmp_path, arms):
    arm = rd.load_arm(str(_arm_file(tmp_path, "ra2", lambda d: d.update(
        gravity=9.81, name="ra2-vertical"))))
    start, goal = [-0.88, 0.0, 0.0, 0.0], [0.88, 0.0, 0.0, 0.0]
    up = rd.make_steering(arm, "bang-bang")(start, goal)
    _verified(arm, up)
    # the horizontal arm's optimum does not reach the goal under gravity
    flat = rd.make_steering(arms["ra2"], "bang-bang")(start, goal)
    assert flat.success and not verify(arm, flat).verified


def _passive_elbow(d):
    d.update(name="ra2-passive-elbow")
    d["motors"][1] = None
    d["friction"][1] = {"coulomb": 0.0, "viscous": 0.0}


def test_a_passive_elbow_has_no_actuator_and_matches_the_plant(tmp_path):
    from resarm_drake.arms.armfile import arm_dict
    arm = rd.load_arm(str(_arm_file(tmp_path, "ra2", _passive_elbow)))
    assert arm.params.motors[1].passive and arm.torque_limits[1] == 0.0
    assert arm.plant.num_actuators() == 1  # Drake's own: no transmission on the elbow
    assert arm_dict(arm.params)["motors"][1] is None  # written back as a passive joint
    assert _compiled_against_plant(arm) <= 1e-9


def test_a_passive_elbow_is_steered_with_the_shoulder_alone_and_verified(tmp_path):
    """A goal that the shoulder's motor reaches by construction (push, pull, push: 0.28 s, the
    elbow swinging freely), then the steering from the start on its own."""
    from resarm_drake.steering.verify import resimulate
    arm = rd.load_arm(str(_arm_file(tmp_path, "ra2", _passive_elbow)))
    T = arm.torque_limits[0]
    start = np.array([-0.5, 0.0, 0.0, 0.0])
    built = [(np.array([T, 0.0]), 0.12), (np.array([-T, 0.0]), 0.10), (np.array([T, 0.0]), 0.06)]
    goal = resimulate(arm, start, built, max_step=1e-4).final_state
    assert abs(goal[1]) > 1.0 and abs(goal[3]) > 1.0  # the elbow has swung
    steer = rd.make_steering(arm, "bang-bang")
    # the elbow motor's switches change nothing: 16 distinct torque sequences of the 32
    assert len(steer.candidates) == 16
    assert len({(np.asarray(c[2]) + 0.0).tobytes() for c in steer.candidates}) == 16
    res = steer(start, goal)
    check = _verified(arm, res)
    assert check.within_joint_limits and check.within_velocity_limits
    assert all(float(torque[1]) == 0.0 for torque, _ in res.segments)
    # within the steering's goal tolerance of the construction's time, or faster
    assert res.duration <= 0.28 + 1e-6


def _acrobot_like(d):
    """A vertical arm whose shoulder is passive and whose elbow's motor rides on link 1."""
    d.update(name="ra2-acrobot", gravity=9.81, spring=None,
             motor_jacobian=[[1.0, 0.0], [0.0, 1.0]])
    d["motors"][0] = None
    d["motors"][1]["rotor_inertia"] = 0.0
    d["friction"][0] = {"coulomb": 0.0, "viscous": 0.0}


def test_a_passive_shoulder_with_the_elbow_driven_matches_the_plant(tmp_path):
    arm = rd.load_arm(str(_arm_file(tmp_path, "ra2", _acrobot_like)))
    assert arm.torque_limits[0] == 0.0 and arm.plant.num_actuators() == 1
    assert _compiled_against_plant(arm) <= 1e-9
    # the elbow's torque acts on the relative angle alone: at rest, hanging straight down
    # (no gravity torque), the elbow's torque less its Coulomb friction moves it
    x = np.array([-np.pi / 2, 0.0, 0.0, 0.0])
    fc = arm.params.friction[1].coulomb
    M = arm.mass_matrix(x[:2])
    assert np.allclose(arm.acceleration(x, np.array([0.0, 1.0]))[0],
                       np.linalg.solve(M, [0.0, 1.0 - fc]), atol=1e-9)


@pytest.mark.parametrize("change, needle", [
    (lambda d: d["motors"].__setitem__(slice(None), [None, None]), "at least one joint"),
    (lambda d: d.update(motor_jacobian=[[1.0, 0.0], [0.0, 1.0]]), "rotor_inertia 0"),
    (lambda d: d.update(motor_jacobian=[[1.0, 0.0], [0.5, 1.0]]), "motor_jacobian must be"),
])
def test_motors_that_the_model_cannot_take_are_one_line(tmp_path, change, needle):
    with pytest.raises(rd.ParameterError, match=needle):
        rd.load_arm(str(_arm_file(tmp_path, "ra2", change)))


@pytest.mark.parametrize("change, needle", [
    (lambda t: __import__("re").sub(r"<collision>.*?</collision>", "", t, flags=16),
     "0 collision geometries"),
    (lambda t: t.replace('capsule radius="0.001"', 'capsule radius="0.05"'), "not the arm file"),
])
def test_a_urdf_whose_collision_geometry_is_not_the_arm_files_is_refused(tmp_path, change,
                                                                        needle):
    """Without collision blocks nothing would be checked; with 5 cm capsules Drake would
    report 5 cm less clearance than the arm file's links have: both are bad input."""
    import yaml
    from resarm_drake.arms.armfile import arm_dict, urdf_text
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(change(urdf_text(ARMS["ra2"])))
    d = arm_dict(ARMS["ra2"])
    d.update(name=f"ra2-own-urdf-{len(needle)}", urdf=str(urdf))  # a name per case
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(d))
    with pytest.raises(rd.ParameterError, match=needle):
        rd.load_arm(str(path))


def test_pontryagins_conditions_hold_on_the_optima_and_fail_off_them(tmp_path, arms):
    """One costate fits the switches of the thesis optimum and of the pumping optimum, and
    the switching function opposes the torque on every arc; a motion that is not optimal
    (a pumping guess pulled onto the goal, not yet descended) fails."""
    from resarm_drake.steering.necessary import check_switching_function
    from resarm_drake.steering.bang_bang_one_dof import newton_1dof
    steer = rd.make_steering(arms["ra1"], "bang-bang")
    res = steer(*DEFAULT)
    assert check_switching_function(steer, res)["holds"]
    pump = spring_arm(tmp_path, "ra1", 6000.0, 60.0, top_speed=40.0)
    ps = rd.make_steering(pump, "bang-bang")
    assert check_switching_function(ps, ps(*DEFAULT))["holds"]
    # a pumping motion that reaches the goal but is not optimal: a chain crossing's guess
    # pulled onto the goal by Gauss-Newton, before the descent
    x0, x1 = np.array(DEFAULT[0]), np.array(DEFAULT[1])
    signs, guess = ps.multi_switch_guesses(x0, x1)[0]
    tq = np.array(signs) * float(pump.torque_limits[0])
    tv, rn = newton_1dof(x0, x1, tq, guess, ps.fast.P, ps.h_max, ps.scale, 2.0, 40, 1e-10,
                         False)
    other = ps.make_result(x0, x1, tq[:, None], tv, {})
    assert other.goal_error <= GOAL_TOLERANCE
    assert other.duration > ps(*DEFAULT).duration + 1e-3
    assert not check_switching_function(ps, other)["holds"]


def _ra2_top_speeds(tmp_path, v1=6.0, v2=8.0):
    """ra2 with top speeds of 6 and 8 rad/s: its free optimum peaks at 7.7 and 12.0."""
    p = dataclasses.replace(ARMS["ra2"], velocity_limits=((-v1, v1), (-v2, v2)),
                            name=f"ra2-v{v1:g}-{v2:g}")
    return rd.load_arm(str(dump_arm(p, tmp_path / f"{p.name}.yaml")))


def test_holding_torques_keep_the_joint_s_speed(arms):
    from resarm_drake.arms.fast import FastArm
    from resarm_drake.polish import holding_torques
    arm = arms["ra2"]
    fast = FastArm(arm.params)
    tmax = np.asarray(arm.torque_limits)
    for x in ([0.2, -0.3, 5.0, 3.0], [-0.5, 0.4, -4.0, 6.5], [0.0, 0.0, 2.0, -7.0]):
        for joint in (0, 1):
            tau = holding_torques(fast, np.array(x), tmax.copy(), joint, tmax)
            assert tau is not None and np.all(np.abs(tau) <= tmax)
            acc = fast.acceleration(np.array(x), tau)[0]
            # the acceleration is affine in the torques while both joints slip: exact to
            # rounding (rad/s^2 of order 100)
            assert abs(acc[joint]) <= 1e-9


def test_a_polish_under_top_speeds_inserts_holds_and_verifies(tmp_path, arms):
    """The free optimum, far above the top speeds, polished under them: where a speed limit
    binds the program may grow a hold, and within four rounds a verified motion comes."""
    from resarm_drake.polish import polish
    arm = _ra2_top_speeds(tmp_path)
    free = rd.make_steering(arms["ra2"], "bang-bang")(arm.default_start, arm.default_goal)
    res = polish(arm, arm.default_start, arm.default_goal, free.segments, feasible_input=False,
                 rounds=4)
    assert res.verified and res.check.within_velocity_limits
    assert len(res.segments) > len(free.segments) and res.duration > free.duration


def test_roots_above_the_top_speeds_end_the_steering_and_give_the_unlimited_optimum(
        tmp_path, arms):
    """Where every root of the primary stage exceeds a top speed, the later stages (slower
    roots) are not tried: the optimum under the top speeds holds them.  The fastest such
    root is the steering's answer without its top speeds, taken from the candidates."""
    from resarm_drake.optimal_motion import unlimited_optimum
    arm = _ra2_top_speeds(tmp_path)
    steer = rd.make_steering(arm, "bang-bang")
    res = steer(arm.default_start, arm.default_goal)
    assert not res.success
    assert all(stage.startswith("screen") for stage in res.info["stages"])
    over = [c for c in res.info["candidates"] if c["reached"] and c["within_joint_limits"]]
    assert over and not any(c["within_limits"] for c in over)
    free = unlimited_optimum(steer, arm.default_start, arm.default_goal, res)
    unlimited = rd.make_steering(arm, "bang-bang", enforce_limits=False)(
        arm.default_start, arm.default_goal)
    assert free.duration == pytest.approx(unlimited.duration, abs=1e-9)
    assert not arm.within_velocity_limits(free.states)


def test_a_two_dof_structure_beyond_three_switches_is_found_and_verified(tmp_path, arms):
    """ra2 with the 4x spring: the fastest motion has five arcs (both motors switching
    at once), which none of the steering's 32 three-switch candidates has; ``rd.optimal``
    finds it from a collocation and verifies it.  On the thesis's ra2 the steering's answer
    stands (it is the optimum: the refinement finds nothing faster)."""
    from resarm_drake.polish import POLISH_TOLERANCE
    arm = spring_arm(tmp_path, "ra2", 600.0, 24.0)
    steered = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    best = rd.optimal(arm)
    assert best.success and best.verified and best.check.within_velocity_limits
    assert "refined_structure" in best.extra and len(best.segments) > 4
    assert best.duration < steered.duration * (1 - 1e-3)
    assert best.goal_tolerance == POLISH_TOLERANCE
    assert best.check.resim_goal_error <= POLISH_TOLERANCE
    thesis = rd.optimal(arms["ra2"])
    assert "refined_structure" not in thesis.extra and len(thesis.segments) == 4
    unrefined = rd.optimal(arm, refine=False)
    assert unrefined.duration == pytest.approx(steered.duration, abs=1e-12)


def test_a_refinement_whose_first_structure_fails_tries_more_knots(tmp_path):
    """ra2 with a 1800 N/m, 6 N spring: the 41-knot collocation's snapped structure does
    not polish to a verified motion (its program ends at an error); at 61 knots it does,
    2.7 % faster than the three-switch answer."""
    arm = spring_arm(tmp_path, "ra2", 1800.0, 6.0)
    best = rd.optimal(arm)
    refined = best.extra["refined_structure"]
    assert refined["knots"] == 61 and best.verified and best.check.within_velocity_limits
    assert best.duration < refined["steering_duration"] * (1 - 0.02)


def test_a_within_limits_answer_with_a_faster_root_above_them_is_flagged():
    from types import SimpleNamespace

    from resarm_drake.optimal_motion import faster_over_top_speeds

    def cand(duration, within, joints=True):
        return {"reached": True, "within_joint_limits": joints, "within_limits": within,
                "duration": duration}
    answer = SimpleNamespace(duration=0.6, info={"candidates": [cand(0.6, True)]})
    assert not faster_over_top_speeds(answer)
    answer.info["candidates"].append(cand(0.7, False))  # slower: the answer stands
    assert not faster_over_top_speeds(answer)
    answer.info["candidates"].append(cand(0.5, False, joints=False))  # off the joint limits
    assert not faster_over_top_speeds(answer)
    answer.info["candidates"].append(cand(0.5, False))
    assert faster_over_top_speeds(answer)


def test_a_collocation_guess_keeps_the_speeds_within_the_top_speeds(tmp_path, arms):
    from resarm_drake.optimal_motion import collocation_guess
    arm = _ra2_top_speeds(tmp_path)
    free = rd.make_steering(arms["ra2"], "bang-bang")(arm.default_start, arm.default_goal)
    ts, xs, us = collocation_guess(arm, free, 61)
    assert ts.shape == (61,) and xs.shape == (61, 4) and us.shape == (61, 2)
    assert np.all(np.abs(xs[:, 2]) <= 6.0) and np.all(np.abs(xs[:, 3]) <= 8.0)
    assert np.abs(free.states[:, 2:]).max() > 8.0  # the clip did something
    assert np.allclose(xs[[0, -1]], [arm.default_start, arm.default_goal], atol=1e-6)
    # every knot's input is one of the answer's bang torques
    assert all(any(np.array_equal(u, t) for t, _d in free.segments) for u in us)


@pytest.mark.slow  # about a minute: ten polish rounds
def test_a_two_dof_arm_under_top_speeds_gets_a_verified_optimum(tmp_path, arms):
    arm = _ra2_top_speeds(tmp_path)
    best = rd.optimal(arm)
    assert best.success and best.verified and "held_at_top_speeds" in best.extra
    from resarm_drake.polish import POLISH_TOLERANCE
    assert best.goal_tolerance == POLISH_TOLERANCE  # a polished answer's, stated
    assert best.check.resim_goal_error <= POLISH_TOLERANCE and best.check.within_velocity_limits
    peaks = np.abs(best.result.states[:, 2:]).max(axis=0)
    assert peaks[0] <= 6.0 and peaks[1] <= 8.0
    assert best.duration > rd.optimal(arms["ra2"]).duration


def test_the_command_says_how_a_two_dof_answer_was_found(tmp_path):
    """Text and JSON of ``resarm optimal`` for the 4x ra2: the refined structure's arcs
    and the steering's slower three-switch time, not signs and switches that it has not."""
    import json
    import subprocess
    import sys
    arm = spring_arm(tmp_path, "ra2", 600.0, 24.0)
    path = str(tmp_path / f"{arm.name}.yaml")

    def run(*extra):
        p = subprocess.run([sys.executable, "-m", "resarm_drake", "optimal", "--arm", path,
                            *extra], capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
        return p.stdout
    out = json.loads(run("--json"))
    refined = out["refined_structure"]
    assert len(out["segments"]) == refined["segments"] > 4
    assert out["duration"] < refined["steering_duration"] and out["verified"]
    assert "startup_s" not in out  # no warm-up solve on the default pair
    text = run()
    assert (f"{len(out['segments'])} arcs, faster than the steering's three-switch "
            f"{refined['steering_duration']:.6f} s") in text
    assert "signs None" not in text
