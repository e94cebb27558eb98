"""Two-dof planning: pseudometrics, the greedy variant, obstacles, the planner properties on ra2."""

import json
import subprocess
import sys

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.collision import DrakeCollisionChecker, FastCollisionChecker
from resarm_drake.planning import RRTStarSettings, build_planner
from resarm_drake.planning.presets import REGION_6_9_OBSTACLES
from resarm_drake.planning.metrics import ComplexPenalty, ScaledEuclidean, SimplePenalty

OBSTACLE = (0.9, 0.0, 0.2)


def test_simple_penalty_drops_the_wrong_side():
    m, e = SimplePenalty(2, 0.1), ScaledEuclidean(2, 0.1)
    target = np.array([0.0, 0.0, 5.0, -5.0])  # dof 1 moving up, dof 2 moving down
    X = np.array([[-0.1, 0.1, 4.0, -4.0],   # left of dof 1, right of dof 2: fine
                  [0.1, 0.1, 4.0, -4.0],    # wrong side of dof 1
                  [-0.1, -0.1, 4.0, -4.0]])  # wrong side of dof 2
    d = m(X, target)
    assert d[0] == pytest.approx(e(X, target)[0]) and np.isinf(d[1]) and np.isinf(d[2])
    # at rest no side is wrong
    assert np.all(np.isfinite(m(X, np.zeros(4))))


def test_complex_penalty_multiplies_wrong_side_only():
    e = ScaledEuclidean(2, 0.1)
    m = ComplexPenalty(2, 0.1, 2.0, 2.0, omega_max=[10.0, 10.0])
    target = np.array([0.0, 0.0, 5.0, 0.0])
    right = np.array([[-0.2, 0.0, 5.0, 0.0]])
    level = np.array([[0.2, 0.0, 5.0, 0.0]])  # wrong side, alpha = 90 deg, no speed difference
    steep = np.array([[0.2, 0.0, 9.0, 0.0]])  # wrong side, smaller alpha, larger speed gap
    assert m(right, target)[0] == pytest.approx(e(right, target)[0])
    assert m(level, target)[0] == pytest.approx(2.0 * e(level, target)[0])  # angle factor at max
    r = m(steep, target)[0] / e(steep, target)[0]
    assert 1.0 < r <= 4.0


@pytest.fixture(scope="module", params=[0.0, 0.5], ids=["uniform", "path-bias"])
def greedy_run(arms, request):
    """Greedy runs with the obstacle: uniform samples, and half of them near the best path."""
    arm = arms["ra2"]
    steer = rd.make_steering(arm, "bang-bang", fallback_starts=0)
    s = RRTStarSettings(iterations=40, neighbors=10, seed=1, variant="greedy", cutoff=None,
                        path_bias=request.param)
    p = build_planner(arm, steer, arm.default_start, arm.default_goal, s,
                      (np.array(REGION_6_9_OBSTACLES[0]), np.array(REGION_6_9_OBSTACLES[1])), 0.1,
                      "simple-penalty", [OBSTACLE])
    return arm, steer, p, p.run()


@pytest.mark.slow  # two greedy runs of 40 iterations (minutes)
def test_ra2_planner_properties(greedy_run):
    arm, steer, p, res = greedy_run
    costs = [h[2] for h in res.history]
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    fast = FastCollisionChecker(arm, [OBSTACLE])
    for v in range(1, p.n):
        torques, durations = p.edges[v]
        assert p.cost[v] == pytest.approx(p.cost[p.parent[v]] + float(np.sum(durations)), abs=1e-9)
        u, seen = v, set()
        while u != -1:
            assert u not in seen
            seen.add(u)
            u = p.parent[u]
        xf, lo, hi, xs = steer.propagate(p.states[p.parent[v]], torques, durations, with_states=True)
        np.testing.assert_allclose(xf, p.states[v], atol=1e-9)  # dynamically consistent
        assert np.all(lo >= arm.joint_lower - 1e-9) and np.all(hi <= arm.joint_upper + 1e-9)
        assert fast.states_free(xs)  # every edge clear of the obstacle at its 1 ms samples
    assert res.counters["goal_attempts"] > 0


@pytest.mark.slow
def test_ra2_result_is_collision_free_on_drake_geometry(greedy_run):
    """Re-simulated on the plant at 1 ms and checked with Drake's SceneGraph."""
    arm, _steer, p, res = greedy_run
    assert res.status == "success", "the greedy variant finds the goal within 40 iterations"
    from resarm_drake.arms.simulate import resimulate
    sim = resimulate(arm, arm.default_start, res.segments, max_step=1e-3)
    assert np.max(np.diff(sim.times)) <= 1e-3 + 1e-12
    drake = DrakeCollisionChecker(arm, [OBSTACLE])
    assert min(drake.distance(x[:2]) for x in sim.states) >= 0.0
    assert arm.within_joint_limits(sim.q_min) and arm.within_joint_limits(sim.q_max)
    d = (sim.final_state - arm.default_goal) * [1, 1, 0.1, 0.1]
    assert np.sqrt(d @ d) <= p.settings.goal_tolerance + 1e-6


def run(*args):
    return subprocess.run([sys.executable, "-m", "resarm_drake.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_plan_ra2_json_with_obstacle_tree_only(tmp_path):
    """Polish off: the tree's own best is the answer; the settings are recorded."""
    p = run("plan", "--arm", "ra2", "--iterations", "40", "--neighbors", "10", "--seed", "1",
            "--polish", "off", "--obstacle", "0.9", "0", "0.2",
            "--region", "-1.0472", "1.0472", "-2.2689", "2.2689", "-5", "12", "-14", "14",
            "--json", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr  # seed 1 reaches the goal within 40 greedy iterations
    out = json.loads(p.stdout)
    assert out["arm"] == "ra2" and out["obstacles"] == [[0.9, 0.0, 0.2]]
    assert out["settings"]["variant"] == "greedy" and out["settings"]["metric"] == "simple-penalty"
    assert out["settings"]["polish"] is False and "polished" not in out
    for key in ("segments", "history", "steer_calls", "rewire_attempts", "goal_attempts"):
        assert key in out
    assert out["verified"] and out["collision_free"] and out["motion"] in ("push", "pull")
    assert out["duration"] == out["planned"]["duration"]
    assert (tmp_path / "cspace.png").exists() and (tmp_path / "workspace.png").exists()
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["settings"] == out["settings"]


@pytest.mark.parametrize("args, needle", [
    (["--obstacle", "0.8", "0", "-0.1"], "radius"),
    (["--obstacle", "0.4", "-0.5", "0.2"], "start state collides"),
    (["--obstacle", "0.4", "0.5", "0.2"], "goal state collides"),
    (["--variant", "fancy"], "invalid choice"),
])
def test_plan_ra2_bad_input(args, needle):
    p = run("plan", "--arm", "ra2", "--iterations", "5", *args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr


def test_the_tree_steers_on_one_thread_while_the_seeds_process_works():
    """Issue 48 item 4: while the seeds' process collocates on the other core, the tree's
    compiled screen runs on one thread (its two threads would wait on each other); the
    threads are given back when the seeds end or the run does, and the run reports its
    steering calls per second in that phase."""
    import numba
    threads_before = numba.get_num_threads()
    seen = []

    def should_stop():
        seen.append(numba.get_num_threads())
        return False

    res = rd.plan("ra2", obstacles=[(0.8, 0.0, 0.2)], seed=0, time_budget=8.0,
                  should_stop=should_stop)
    assert res["tree_threads_with_seeds"] == 1
    assert 1 in seen  # asked between the tree's iterations, while the seeds worked
    assert numba.get_num_threads() == threads_before
    rate = res["steer_calls_per_s_with_seeds"]
    assert rate is None or rate > 0
