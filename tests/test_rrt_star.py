"""RRT* properties (OMPL / underactuated style) on both one-dof arms."""

import json
import subprocess
import sys

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.planning import RRTStarSettings, build_planner, default_region
from resarm_drake.steering import planner_steering
from resarm_drake.steering.common import goal_distance

#: case -> (arm, settings); the last one draws half its samples near the best path
CASES = {"linear1": ("linear1", dict(iterations=400, neighbors=50)),
         "ra1": ("ra1", dict(iterations=250, neighbors=30)),
         "linear1-path-bias": ("linear1", dict(iterations=400, neighbors=50, path_bias=0.5))}


@pytest.fixture(scope="module")
def planners(arms):
    out = {}
    for name, (arm_name, kw) in CASES.items():
        arm = arms[arm_name]
        steer = rd.make_steering(arm)
        settings = RRTStarSettings(cutoff=0.5, goal_bias=0.1, seed=3, **kw)
        p = build_planner(arm, steer, arm.default_start, arm.default_goal, settings,
                          default_region(arm), 0.1)
        out[name] = (p, p.run(), steer)
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_best_cost_never_increases(planners, name):
    _p, res, _s = planners[name]
    costs = [h[2] for h in res.history]
    assert costs, "a solution is found"
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    assert all(h2[0] >= h1[0] and h2[1] >= h1[1] for h1, h2 in zip(res.history, res.history[1:]))


@pytest.mark.parametrize("name", list(CASES))
def test_costs_are_parent_plus_edge_and_no_cycle(planners, name):
    p, _res, _s = planners[name]
    for v in range(1, p.n):
        torques, durations = p.edges[v]
        assert p.cost[v] == pytest.approx(p.cost[p.parent[v]] + float(np.sum(durations)), abs=1e-9)
        seen, u = set(), v
        while u != -1:
            assert u not in seen, "cycle"
            seen.add(u)
            u = p.parent[u]
        assert 0 in seen, "every vertex hangs from the root"


@pytest.mark.parametrize("name", list(CASES))
def test_tree_is_dynamically_consistent(planners, name):
    """Every edge's controls, simulated from the parent's stored state, give the child's state."""
    p, _res, steer = planners[name]
    for v in range(1, p.n):
        torques, durations = p.edges[v]
        xf, *_ = steer.propagate(p.states[p.parent[v]], torques, durations)
        # exact connections end on the sampled state; numerical ones were re-applied on rewire
        tol = 1e-6 if steer.exact_connections else 1e-12
        assert goal_distance(xf, p.states[v]) <= tol, v


@pytest.mark.parametrize("name", list(CASES))
def test_returned_trajectory_reaches_goal_and_resimulates(planners, arms, name):
    p, res, steer = planners[name]
    assert res.status == "success"
    assert np.allclose(res.path[0], p.start)
    assert goal_distance(res.path[-1], p.goal) <= p.settings.goal_tolerance
    from resarm_drake.arms.simulate import resimulate
    arm = arms[CASES[name][0]]
    sim = resimulate(arm, p.start, res.segments)
    assert goal_distance(sim.final_state, res.path[-1]) <= 1e-6  # integrator error bound
    assert arm.within_joint_limits(sim.q_min) and arm.within_joint_limits(sim.q_max)
    assert res.duration >= steer(p.start, p.goal).duration - 1e-9  # never beats the optimum


def test_same_seed_same_tree(arms):
    arm = arms["linear1"]
    runs = []
    for _ in range(2):
        s = RRTStarSettings(iterations=150, neighbors=20, seed=11)
        p = build_planner(arm, rd.make_steering(arm), arm.default_start, arm.default_goal, s,
                          default_region(arm), 0.1)
        p.run()
        runs.append((p.states.copy(), list(p.parent)))
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1] == runs[1][1]


@pytest.mark.parametrize("kw, needle", [
    (dict(neighbors=0), "neighbors"), (dict(cutoff=0.0), "cutoff"), (dict(goal_bias=1.5), "goal bias"),
    (dict(time_budget=-1.0), "time budget"), (dict(iterations=None), "iteration count"),
    (dict(path_bias=1.0), "path bias")])
def test_bad_settings_raise(kw, needle):
    with pytest.raises(rd.ParameterError, match=needle):
        RRTStarSettings(**kw)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "resarm_drake.cli", "plan", *args],
                          capture_output=True, text=True, timeout=600)


def test_plan_cli_json_out_and_resume(tmp_path):
    out = tmp_path / "run"
    p = _cli("--arm", "linear1", "--iterations", "300", "--neighbors", "30", "--polish", "off",
             "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    first = json.loads(p.stdout)
    for key in ("arm", "status", "duration", "segments", "history", "iterations", "vertices",
                "steer_calls", "steer_successes", "wall_s"):
        assert key in first
    assert (out / "checkpoint.npz").is_file() and (out / "tree.png").is_file()
    p = _cli("--resume", str(out), "--iterations", "200", "--json")
    assert p.returncode == 0, p.stderr
    second = json.loads(p.stdout)
    assert second["iterations"] == 500 and second["vertices"] >= first["vertices"]
    assert second["duration"] <= first["duration"] + 1e-12
    # the resumed run keeps the original settings
    shown = [json.loads(_cli(*a, "--show-settings").stdout) for a in (
        ("--arm", "linear1", "--iterations", "300", "--neighbors", "30", "--polish", "off"),
        ("--resume", str(out), "--iterations", "300"))]
    assert shown[0] == shown[1] == first["settings"]
    assert _cli("--arm", "linear1", "--out", str(out), "--iterations", "5").returncode == 2


@pytest.mark.parametrize("args, needle", [
    (["--iterations", "10", "--neighbors", "0"], "neighbors"),
    (["--iterations", "10", "--cutoff", "-1"], "cutoff"),
    (["--iterations", "10", "--goal-bias", "2"], "goal bias"),
    (["--iterations", "10", "--path-bias", "-0.1"], "path bias"),
    (["--time-budget", "0"], "time budget"),
    (["--iterations", "0"], "iterations"),
    (["--iterations", "10", "--region", "-0.5", "0.5", "-5", "5"], "outside the sampling region"),
    (["--preset", "thesis-9.9"], "unknown preset"),
    (["--preset", "thesis-6.9d", "--arm", "ra1"], "is for arm ra2"),
])
def test_plan_bad_settings_exit_2(args, needle):
    p = _cli("--arm", "ra1", *args)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and needle in p.stderr


def test_informed_sampling_keeps_properties_and_only_draws_useful_states(arms):
    arm = arms["linear1"]
    steer = rd.make_steering(arm)
    s = RRTStarSettings(iterations=600, neighbors=30, seed=5, informed=True)
    p = build_planner(arm, steer, arm.default_start, arm.default_goal, s, default_region(arm), 0.1)
    drawn = []
    orig = p._sample

    def spy():
        x, g = orig()
        _, best = p.best_goal()
        if x is not None and best is not None and not g:
            drawn.append((x, best))
        return x, g
    p._sample = spy
    res = p.run()
    assert res.status == "success" and drawn
    for x, best in drawn:
        bound = steer.time_lower_bound(p.start, x)[0] + steer.time_lower_bound(x, p.goal)[0]
        assert bound < best
    costs = [h[2] for h in res.history]
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    for v in range(1, p.n):
        assert p.cost[v] == pytest.approx(p.cost[p.parent[v]] + float(np.sum(p.edges[v][1])), abs=1e-9)


def test_path_bias_draws_near_the_best_path_and_is_seeded(arms):
    """Path-biased samples lie in the region; their share and spread follow the settings."""
    arm = arms["linear1"]
    trees = []
    for _ in range(2):
        s = RRTStarSettings(iterations=300, neighbors=30, seed=9, path_bias=0.5)
        p = build_planner(arm, rd.make_steering(arm), arm.default_start, arm.default_goal, s,
                          default_region(arm), 0.1)
        p.run()
        trees.append((p.states.copy(), list(p.parent)))
    assert np.array_equal(trees[0][0], trees[1][0]) and trees[0][1] == trees[1][1]
    states = p._best_path_states()
    lo, hi = p.sampler.lower, p.sampler.upper
    draws = np.array([p._sample_near_path() for _ in range(2000)])
    assert np.all(draws >= lo) and np.all(draws <= hi)
    # distance to the nearest path state, in region widths: the noise scale is at most
    # PathBiasedSampler.NOISE[1] per component, so nearly all draws lie within 3 of those scales
    gap = np.min(np.linalg.norm((draws[:, None, :] - states[None]) / (hi - lo), axis=2), axis=1)
    assert np.mean(gap <= 3 * np.sqrt(draws.shape[1]) * p.path_sampler.NOISE[1]) > 0.99
    uniform = p.sampler.sample_uniform(2000)
    gap_u = np.min(np.linalg.norm((uniform[:, None, :] - states[None]) / (hi - lo), axis=2), axis=1)
    assert np.median(gap) < 0.5 * np.median(gap_u)
    assert p.counters["path_samples"] > 0


def _ra2_planner(arm, batch, iterations=30, seed=4, obstacles=(), steer_budget=True):
    from resarm_drake.planning.presets import REGION_RA2
    steer = planner_steering(arm, "bang-bang")
    s = RRTStarSettings(iterations=iterations, neighbors=50, cutoff=None, goal_bias=0.1,
                        variant="greedy", path_bias=0.5, seed=seed, batch=batch,
                        steer_budget=steer_budget)
    region = tuple(np.array(b, dtype=float) for b in REGION_RA2)
    return build_planner(arm, steer, arm.default_start, arm.default_goal, s, region, 0.1,
                         "simple-penalty", obstacles), steer


@pytest.mark.parametrize("seed", [4, 9])
def test_batched_rewire_screens_give_the_one_by_one_tree(arms, seed):
    """Batched connection attempts (one compiled screen of a rewire's targets) change how the
    screen is scheduled, not its answers: the same seed grows the same tree, bit for bit."""
    trees = {}
    for batch in (False, True):
        p, steer = _ra2_planner(arms["ra2"], batch, seed=seed)
        p.run()
        trees[batch] = (p.states.copy(), list(p.parent), list(p.cost), dict(p.counters),
                        steer.prescreen_hits)
    (xa, pa, ca, na, ha), (xb, pb, cb, nb, hb) = trees[False], trees[True]
    assert ha == 0 and "prescreened" not in na
    assert nb["prescreened"] > 0 and hb > 0  # the batched run did use batched screens
    assert np.array_equal(xa, xb) and pa == pb and ca == cb
    for key in ("steer_calls", "steer_successes", "rewire_attempts", "rewire_successes"):
        assert na[key] == nb[key]


def test_steer_budget_off_steers_every_attempt_in_full(arms):
    """steer_budget=False (the thesis's way of counting successes): no connection attempt is
    given a budget, and the batched rewire screens are made for those calls (they are used)."""
    p, steer = _ra2_planner(arms["ra2"], True, iterations=20, seed=4, steer_budget=False)
    budgets = []
    call = steer.__call__

    class Recorder:
        accepts_budget = steer.accepts_budget

        def __getattr__(self, name):
            return getattr(steer, name)

        def __call__(self, a, b, max_duration=None):
            budgets.append(max_duration)
            return call(a, b, max_duration=max_duration)

    p.steer = Recorder()
    p.run()
    assert budgets and all(b is None for b in budgets)
    assert p.counters["prescreened"] > 0 and steer.prescreen_hits > 0
    with pytest.raises(rd.ParameterError):
        RRTStarSettings(steer_budget="no")


def test_prescreen_answer_is_the_single_call_and_stale_inputs_screen_afresh(arms):
    arm = arms["ra2"]
    steer = planner_steering(arm, "bang-bang")
    from resarm_drake.steering.pairs import reachable_pairs
    pairs = reachable_pairs(arm, 4, 0.1, seed=2)
    x0 = pairs[0][0]
    X = np.array([p[1] for p in pairs])
    budgets = [1.0, None, 0.8, 0.5]
    alone = [steer(x0, x, max_duration=b) for x, b in zip(X, budgets)]
    assert steer.prescreen(x0, X, budgets) == 4
    hits = steer.prescreen_hits
    batched = [steer(x0, x, max_duration=b) for x, b in zip(X, budgets)]
    assert steer.prescreen_hits == hits + 4
    assert any(a.success for a in alone)
    for a, b in zip(alone, batched):
        assert a.status == b.status
        assert np.array_equal([a.duration], [b.duration], equal_nan=True)
        assert [d for _t, d in a.segments] == [d for _t, d in b.segments]
    # a budget that differs from the prescreened one screens afresh (no stale answer)
    steer.prescreen(x0, X[:1], [1.0])
    steer(x0, X[0], max_duration=0.9)
    assert steer.prescreen_hits == hits + 4
    steer.clear_prescreen()
    assert not steer._prescreened


def test_plan_progress_in_a_log_is_plain_lines():
    """stderr that is not a terminal (a log file, CI) gets plain progress lines, no \\r bar."""
    # a budget the slowest CI machine's start-up (it counts from the command's start) leaves
    # seconds of planning in: the test is of the log's lines, not of speed
    p = _cli("--arm", "ra1", "--time-budget", "10", "--polish", "off", "--json")
    assert p.returncode == 0, p.stderr[-2000:]
    lines = [ln for ln in p.stderr.splitlines() if "% of the budget" in ln]
    assert lines and all(ln.startswith("[resarm plan] ") for ln in lines)
    assert "\r" not in p.stderr


def test_checkpoint_round_trip_continues_the_same_tree(arms, tmp_path):
    """save_tree -> check_checkpoint -> restore_tree into a fresh planner: the same tree, the
    same counters and RNG, so both grow on identically."""
    from resarm_drake.planning.checkpoint import check_checkpoint, restore_tree, save_tree
    arm = arms["ra1"]

    def fresh():
        s = RRTStarSettings(iterations=60, neighbors=20, seed=5, path_bias=0.5)
        return build_planner(arm, rd.make_steering(arm), arm.default_start, arm.default_goal,
                             s, default_region(arm), 0.1)
    a = fresh()
    a.run()
    problem = {"arm": "ra1", "start": arm.default_start.tolist(), "goal": arm.default_goal.tolist(),
               "obstacles": []}
    config = {"neighbors": 20}
    save_tree(a, tmp_path, problem, config)
    b = fresh()
    restore_tree(b, check_checkpoint(tmp_path, problem, config))
    assert np.array_equal(a.states, b.states) and a.parent == b.parent and a.cost == b.cost
    assert a.counters == b.counters and a.iteration == b.iteration and a.history == b.history
    for (ta, da), (tb, db) in zip(a.edges[1:], b.edges[1:]):
        assert np.array_equal(ta, tb) and np.array_equal(da, db)
    a.run()
    b.run()
    assert np.array_equal(a.states, b.states) and a.parent == b.parent and a.cost == b.cost
    # another problem's checkpoint is refused
    with pytest.raises(rd.ResarmError):
        check_checkpoint(tmp_path, {**problem, "goal": [0.5, 0.0]}, config)


def test_run_until_and_on_improvement(arms):
    """The public way to run for a while and observe: until() ends the run, on_improvement()
    sees every improvement of the best cost (the history), and a later run goes on."""
    arm = arms["linear1"]
    s = RRTStarSettings(iterations=400, neighbors=20, seed=2)
    p = build_planner(arm, rd.make_steering(arm), arm.default_start, arm.default_goal, s,
                      default_region(arm), 0.1)
    seen = []
    p.run(until=lambda planner: planner.iteration >= 237,
          on_improvement=lambda planner, c: seen.append((planner.iteration, c)))
    assert p.iteration == 237
    assert seen == [(h[1], h[2]) for h in p.history] and seen
    assert all(b[1] < a[1] for a, b in zip(seen, seen[1:]))
    p.run(until=lambda planner: planner.iteration >= 250)
    assert p.iteration == 250 and p.history[-1][0] >= p.history[0][0]


def test_planner_parts_provide_the_declared_interfaces(arms):
    """Every steering, metric, sampler and validity check of the house provides its
    interface (planning/interfaces.py), and a part that lacks a member is refused when the
    planner is built, with a ParameterError naming what is missing."""
    from resarm_drake.collision import Obstacle
    from resarm_drake.errors import ParameterError
    from resarm_drake.planning.interfaces import Metric, Sampler, Steering, Validity
    from resarm_drake.planning.metrics import METRICS, make_metric
    from resarm_drake.planning.runner import build_planner
    from resarm_drake.planning.sampling import BoxSampler
    from resarm_drake.planning.validity import JointLimitValidity, ObstacleValidity
    from resarm_drake.steering import steering_names_for

    for arm in arms.values():
        for name in steering_names_for(arm):
            assert isinstance(rd.make_steering(arm, name), Steering), (arm.name, name)
        for m in METRICS:
            assert isinstance(make_metric(m, arm.ndof), Metric)
    ra2 = arms["ra2"]
    lo, hi = np.r_[ra2.joint_lower, -5, -5], np.r_[ra2.joint_upper, 5, 5]
    assert isinstance(BoxSampler(lo, hi, ra2.default_goal, 0.1, np.random.default_rng(0)), Sampler)
    assert isinstance(JointLimitValidity(ra2.joint_lower, ra2.joint_upper), Validity)
    assert isinstance(ObstacleValidity(ra2, [Obstacle(0.8, 0.0, 0.2)]), Validity)

    class NoBound:  # a steering without time_lower_bound, prescreen, ...
        exact_connections = False
        goal_tolerance = 1e-6

        def __call__(self, x_from, x_to):
            raise AssertionError("never called")

    s = RRTStarSettings(iterations=5, seed=0)
    with pytest.raises(ParameterError, match="Steering interface.*time_lower_bound"):
        build_planner(ra2, NoBound(), ra2.default_start, ra2.default_goal, s, (lo, hi), 0.1)


def test_informed_sampler_keeps_only_states_that_can_beat_the_cost():
    """InformedSampler returns uniform states whose bound start -> x -> goal is below the
    cost, and None when no state of the box can beat it (a bound in closed form: the
    Euclidean distance, admissible for a unit-speed point)."""
    from resarm_drake.planning.sampling import InformedSampler

    def bound(a, B):
        A, B = np.atleast_2d(a), np.atleast_2d(B)
        return np.linalg.norm(A - B, axis=1)

    box = rd.planning.BoxSampler([-1, -1], [1, 1], [0.5, 0], 0.0, np.random.default_rng(0))
    inf = InformedSampler(box, bound, [-0.5, 0.0], [0.5, 0.0])
    xs = [inf.sample(1.2) for _ in range(200)]
    total = [bound([-0.5, 0], x)[0] + bound(x, [0.5, 0])[0] for x in xs]
    assert max(total) < 1.2  # inside the ellipse with foci start and goal
    assert np.ptp(np.array(xs)[:, 1]) > 0.5  # and spread over it, not one point
    assert inf.sample(0.99) is None  # shorter than the start-goal distance: impossible
