"""Polish, classes, presets and scenes on the real plant, SNOPT and Drake geometry."""

import json
import subprocess
import sys

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.arms.fast import simulate_2dof, simulate_2dof_sensitivity
from resarm_drake.arms.simulate import resimulate
from resarm_drake.collision import DrakeCollisionChecker, FastCollisionChecker, Obstacle
from resarm_drake.planning import PRESETS, PlannerConfig, RRTStarSettings, build_planner
from resarm_drake.planning.classes import path_class, winding_sign
from resarm_drake.polish import (clearance_and_gradient, polish, segments_duration,
                                 simplify_segments, snap_to_bang_bang)
from resarm_drake.steering.common import goal_distance


@pytest.fixture(scope="module")
def ra2_steer(arms):
    return rd.make_steering(arms["ra2"], "bang-bang", all_optima=True, multistart=16)


def _two_edge_path(arm, steer, via):
    a = steer(arm.default_start, via)
    b = steer(a.final_state, arm.default_goal)
    assert a.success and b.success
    return a.segments + b.segments


@pytest.mark.slow  # 10-18 s: the default suite stays within minutes
def test_sample_sensitivities_equal_finite_differences(arms, ra2_steer):
    """d(sample)/d(duration) of the integrator against central differences (h 1e-6 s)."""
    arm = arms["ra2"]
    res = ra2_steer(arm.default_start, arm.default_goal)
    tq = np.repeat(np.array([t for t, _d in res.segments]), 2, axis=0)
    du = np.repeat(np.array([d for _t, d in res.segments]) / 2, 2)
    P = ra2_steer.fast.P
    _xf, _g, T, X, seg, dX = simulate_2dof_sensitivity(arm.default_start.copy(), tq, du, P,
                                                       1e-3, False)
    rng = np.random.default_rng(3)
    checked = 0
    for j in rng.integers(1, len(T), 12):
        i = seg[j]
        if i < 1:
            continue
        off = T[j] - du[:i].sum()

        def state(d, i=i, off=off):
            dd = d[:i + 1].copy()
            dd[i] = off
            return simulate_2dof(arm.default_start.copy(), tq[:i + 1], dd, P, 1e-4, False)[0]
        for k in range(i):
            e = np.zeros(du.size)
            e[k] = 1e-6
            fd = (state(du + e) - state(du - e)) / 2e-6
            # the two integrations take different RK4 steps (1 ms vs 0.1 ms): measured
            # agreement 1e-7 of derivatives of order 100
            np.testing.assert_allclose(dX[j][:, k], fd, atol=1e-5 * max(1.0, np.abs(fd).max()))
            checked += 1
    assert checked >= 10


def test_clearance_gradient_equals_finite_differences(arms):
    arm = arms["ra2"]
    fc = FastCollisionChecker(arm, [Obstacle(0.6, 0.2, 0.1)])
    L = np.array([lk.length for lk in arm.params.links])
    R = fc._cap
    rng = np.random.default_rng(0)
    for q in rng.uniform(arm.joint_lower, arm.joint_upper, (50, 2)):
        d, g = clearance_and_gradient(q, L, R, 0.6, 0.2, 0.1 + fc.margin)
        assert d == pytest.approx(fc.distance(q), abs=1e-12)  # the same closed form
        fd = [(clearance_and_gradient(q + e, L, R, 0.6, 0.2, 0.1 + fc.margin)[0]
               - clearance_and_gradient(q - e, L, R, 0.6, 0.2, 0.1 + fc.margin)[0]) / 2e-7
              for e in np.eye(2) * 1e-7]
        np.testing.assert_allclose(g, fd, atol=1e-6)


def test_polish_free_path_reaches_a_local_optimum(arms, ra2_steer):
    """A 2-edge path (8 segments) polishes to one of the steering's local optima."""
    arm = arms["ra2"]
    best = ra2_steer(arm.default_start, arm.default_goal)
    optima = [c["duration"] for c in best.info["local_optima"]]
    pull = ra2_steer.candidate_result(arm.default_start, arm.default_goal,
                                      best.info["local_optima"][-1])
    via = pull.states[len(pull.states) // 2] + np.array([0.01, -0.01, 0.1, 0.1])
    segs = _two_edge_path(arm, ra2_steer, via)
    planned = segments_duration(segs)
    res = polish(arm, arm.default_start, arm.default_goal, segs)
    assert res.status == "improved" and res.verified
    assert res.duration < planned
    # a local optimum of the same problem: the SNOPT optimality tolerance 1e-8 on durations
    assert min(abs(res.duration - o) for o in optima) < 1e-6, (res.duration, optima)
    sim = resimulate(arm, arm.default_start, res.segments)
    assert goal_distance(sim.final_state, arm.default_goal) <= 1e-5
    assert arm.within_joint_limits(sim.q_min) and arm.within_joint_limits(sim.q_max)
    again = polish(arm, arm.default_start, arm.default_goal, res.segments)
    assert again.duration <= res.duration  # never longer than its input
    assert again.status in ("improved", "not_improved")


def test_an_interrupted_polish_stops_inside_its_program(arms, ra2_steer, monkeypatch):
    """Once ``should_stop()`` is True the running SNOPT program simulates no more (it gets
    its last values back): the polish ends with its input, after two simulations (the
    program's first evaluation, the compiled screen of its answer)."""
    import resarm_drake.arms.fast as fast_module
    arm = arms["ra2"]
    best = ra2_steer(arm.default_start, arm.default_goal)
    via = best.states[len(best.states) // 2] + np.array([0.01, -0.01, 0.1, 0.1])
    segs = _two_edge_path(arm, ra2_steer, via)
    simulations = []
    real = fast_module.simulate_2dof_sensitivity

    def counted(*a):
        simulations.append(1)
        return real(*a)
    monkeypatch.setattr(fast_module, "simulate_2dof_sensitivity", counted)
    res = polish(arm, arm.default_start, arm.default_goal, segs, should_stop=lambda: True)
    assert res.status == "not_improved" and res.duration == segments_duration(segs)
    assert len(res.rounds) == 1 and len(simulations) <= 2
    simulations.clear()
    free = polish(arm, arm.default_start, arm.default_goal, segs, rounds=1)
    assert free.status == "improved" and len(simulations) > 1  # what the stop saved


@pytest.fixture(scope="module")
def obstacle_polish(arms):
    """(0.8, 0): a collocation from a straight line, snapped to bang-bang, polished."""
    from resarm_drake.collocation import collocate
    arm = arms["ra2"]
    obs = [Obstacle(0.8, 0.0, 0.2)]
    col = collocate(arm, arm.default_start, arm.default_goal, init="linear", obstacles=obs)
    segs = snap_to_bang_bang(col.times, col.inputs, arm.torque_limits)
    return arm, obs, col, polish(arm, arm.default_start, arm.default_goal, segs, obs,
                                 feasible_input=False)


def test_polish_around_obstacle_is_verified_by_drake_geometry(obstacle_polish):
    arm, obs, col, res = obstacle_polish
    assert res.status == "improved" and res.verified
    sim = resimulate(arm, arm.default_start, res.segments, max_step=1e-3)
    assert goal_distance(sim.final_state, arm.default_goal) <= 1e-5
    drake = DrakeCollisionChecker(arm, obs)
    assert min(drake.distance(x[:2]) for x in sim.states) >= 0.0
    assert arm.within_joint_limits(sim.q_min) and arm.within_joint_limits(sim.q_max)
    # the free optimum (0.521375 s) runs through this obstacle: the detour is slower
    assert res.duration > 0.5214


def test_a_polish_among_many_obstacles_keeps_the_near_ones_in_its_program(obstacle_polish,
                                                                          monkeypatch):
    """Twenty small obstacles behind the base, within the arm's reach but far from its path:
    the program holds the one near obstacle alone (each obstacle costs a constraint per
    segment and link), so the polish is the one-obstacle polish; the verification still
    sees all 21."""
    polish_module = sys.modules[polish.__module__]
    arm, obs, col, res = obstacle_polish
    behind = [Obstacle(-0.6, y, 0.02) for y in np.linspace(-0.5, 0.5, 20)]
    sizes = []
    program = polish_module._Program

    def spy(arm_, fast, start, goal, torques, obstacles, *args):
        sizes.append(len(obstacles))
        return program(arm_, fast, start, goal, torques, obstacles, *args)

    monkeypatch.setattr(polish_module, "_Program", spy)
    segs = snap_to_bang_bang(col.times, col.inputs, arm.torque_limits)
    many = polish(arm, arm.default_start, arm.default_goal, segs, obs + behind,
                  feasible_input=False)
    assert sizes and set(sizes) == {1}
    assert many.verified and many.duration == res.duration
    sim = resimulate(arm, arm.default_start, many.segments, max_step=1e-3)
    assert FastCollisionChecker(arm, obs + behind).clearance(sim.states).min() >= 0.0


def test_drake_s_check_among_many_obstacles_takes_the_near_ones(obstacle_polish, monkeypatch):
    """The same path with twenty far obstacles beside the near one: the same two clearances,
    and Drake's scene graph built with the near obstacle alone."""
    import resarm_drake.collision as collision
    from resarm_drake.steering.verify import certified_clearance
    arm, obs, _col, res = obstacle_polish
    behind = [Obstacle(-0.6, y, 0.02) for y in np.linspace(-0.5, 0.5, 20)]
    sim = resimulate(arm, arm.default_start, res.segments, max_step=1e-3, dense=True)
    alone = certified_clearance(arm, sim, res.segments, obs)
    built = []
    checker = collision.DrakeCollisionChecker

    def spy(arm_, obstacles, *args):
        built.append(len(obstacles))
        return checker(arm_, obstacles, *args)

    monkeypatch.setattr(collision, "DrakeCollisionChecker", spy)
    assert certified_clearance(arm, sim, res.segments, obs + behind) == alone
    assert built == [1]


def test_polish_of_a_feasible_path_never_gets_longer(obstacle_polish):
    arm, obs, _col, res = obstacle_polish
    # stretch the verified path: split every segment in two (same trajectory)
    split = [(t, d / 2) for t, d in res.segments for _ in range(2)]
    again = polish(arm, arm.default_start, arm.default_goal, split, obs)
    assert again.duration <= segments_duration(split) + 1e-12
    assert again.verified or again.status == "not_improved"
    assert len(simplify_segments(split)) == len(res.segments)


def test_winding_and_classes(arms):
    t = np.linspace(0, np.pi, 50)
    pts = np.column_stack([np.cos(t), np.sin(t)])  # counter-clockwise half circle around 0
    assert winding_sign(pts, (0.0, 0.0)) == "+"
    assert winding_sign(pts[::-1], (0.0, 0.0)) == "-"
    assert winding_sign(pts, (0.0, 2.0)) != winding_sign(pts, (0.0, 0.5))
    arm = arms["ra2"]
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    label = path_class(arm, res.times, res.states, [Obstacle(0.8, 0.0, 0.2)])
    assert label.startswith("push (0.8,0):")


def test_greedy_with_cutoff_connects_only_within_it(arms):
    arm = arms["linear1"]
    steer = rd.make_steering(arm)
    s = RRTStarSettings(iterations=300, neighbors=20, cutoff=0.3, variant="greedy", seed=2)
    from resarm_drake.planning import default_region
    p = build_planner(arm, steer, arm.default_start, arm.default_goal, s, default_region(arm), 0.1)
    p.run()
    assert p.n > 10
    for v in range(1, p.n):
        d = p.metric(p.states[p.parent[v]][None, :], p.states[v])[0]
        assert d <= 0.3 + 1e-9  # the analytic steering ends exactly on the sample


#: The thesis's settings tables (4.4.3, 5.5.3, 6.5.2, 6.6.2, 6.9.3 runs c and d):
#: (arm, iterations, time budget [s], k, cutoff, variant, metric, velocity weight, w bounds).
THESIS_TABLES = {
    "thesis-4.4": ("linear1", 10000, None, 200, 0.5, "standard", "euclidean", 0.1, (12.5,)),
    "thesis-5.5": ("ra1", 10000, None, 200, 0.5, "standard", "euclidean", 0.1, (12.5,)),
    "thesis-6.5": ("ra2", None, 3600.0, 50, 1.0, "standard", "euclidean", 0.1, (15.0, 20.0)),
    "thesis-6.6": ("ra2", 1000, None, 50, None, "greedy", "euclidean", 0.1, (15.0, 20.0)),
    "thesis-6.9c": ("ra2", 5000, None, 50, 1.0, "greedy", "simple-penalty", 0.01, (9.0, 11.0)),
    "thesis-6.9d": ("ra2", 5000, None, 100, 1.0, "greedy", "simple-penalty", 0.01, (9.0, 11.0)),
}


@pytest.mark.parametrize("name", sorted(THESIS_TABLES))
def test_presets_are_the_thesis_tables(name):
    arm, it, budget, k, cutoff, variant, metric, w, speeds = THESIS_TABLES[name]
    preset_arm, c = PRESETS[name]
    assert (preset_arm, c.iterations, c.time_budget, c.neighbors, c.cutoff, c.variant, c.metric,
            c.velocity_weight) == (arm, it, budget, k, cutoff, variant, metric, w)
    lo, hi = c.region
    n = len(lo) // 2
    np.testing.assert_allclose(hi[:n], [np.pi / 3, 130 * np.pi / 180][:n])
    np.testing.assert_allclose(hi[n:], speeds)
    assert c.path_bias == 0.0 and c.polish is False  # the thesis's uniform sampling, no polish
    assert PlannerConfig.from_json(json.loads(json.dumps(c.to_json()))) == c


def test_config_rejects_bad_values():
    for kw in (dict(neighbors=2.5), dict(seed=-1), dict(path_bias=float("nan")),
               dict(velocity_weight=float("inf")), dict(region=((0, 0), (1, float("nan"))))):
        with pytest.raises(rd.ParameterError):
            PlannerConfig(**kw)


def test_scene_file_two_obstacles_other_states(tmp_path):
    """A scene (YAML) with two obstacles and other start / goal states, default settings."""
    scene = tmp_path / "scene.yaml"
    scene.write_text("arm: ra2\nstart: [-0.5, 0.3, 0, 0]\ngoal: [0.7, -0.4, 0, 0]\n"
                     "obstacles:\n  - [0.75, 0.1, 0.1]\n  - [0.2, 0.75, 0.1]\n"
                     "settings:\n  time_budget: 30\n  seed: 3\n")
    p = subprocess.run([sys.executable, "-m", "resarm_drake.cli", "plan", "--scene", str(scene),
                        "--json", "--all-classes"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["start"] == [-0.5, 0.3, 0, 0] and out["goal"] == [0.7, -0.4, 0, 0]
    assert out["obstacles"] == [[0.75, 0.1, 0.1], [0.2, 0.75, 0.1]]
    assert out["settings"]["time_budget"] == 30 and out["settings"]["seed"] == 3
    assert out["verified"] and out["collision_free"]
    # independent re-check of the reported path: plant re-simulation and Drake geometry
    arm = rd.load_arm("ra2")
    segs = [(np.array(s["torque"]), s["duration"]) for s in out["segments"]]
    sim = resimulate(arm, np.array(out["start"]), segs, max_step=1e-3)
    assert goal_distance(sim.final_state, np.array(out["goal"])) <= 1e-4 + 1e-6
    drake = DrakeCollisionChecker(arm, [Obstacle(*o) for o in out["obstacles"]])
    assert min(drake.distance(x[:2]) for x in sim.states) >= 0.0
    # the reported path is the fastest class's
    assert out["classes"][0]["duration"] == out["duration"]
    assert all(a["duration"] <= b["duration"] for a, b in zip(out["classes"], out["classes"][1:]))
