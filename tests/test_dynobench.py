"""Dynobench problems in and solutions out (resarm_drake.dynobench), checked against
Dynobench's own model: its pip package ``dynobench`` (its C++ robot models; its step is the
Euler step with the angles wrapped), run in a process of its own."""

import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake import dynobench as db
from resarm_drake.arms.fast import pack_params

SWING_UP = """name: acrobot_v0-swing_up
environment:
  min: [-2.5, -2.5]
  max: [2.5, 2.5]
  obstacles: []
robots:
  - type: acrobot_v0
    start: [0, 0, 0, 0]
    goal: [3.1415926, 0, 0, 0]
"""


def _dynobench_steps(states, actions):
    """Dynobench's own step (pip package, ``Model_robot.stepOut``) from each state under its
    action, and its distance of the last state to the first of ``states`` given as goal:
    run in a child process (its C++ prints to stdout; its libraries stay apart from
    Drake's).  None where the package is not installed."""
    script = textwrap.dedent("""
        import json, sys
        import numpy as np
        try:
            import dynobench
        except ImportError:
            print(json.dumps(None)); sys.exit(0)
        P = dynobench.PKGDIR
        data = json.loads(sys.stdin.read())
        m = dynobench.robot_factory_with_env(P + "models/acrobot_v0.yaml",
                                             P + "envs/acrobot_v0/swing_up_empty.yaml")
        out = [m.stepOut(np.array(x), np.array(u), 0.01).tolist()
               for x, u in zip(data["states"], data["actions"])]
        d = m.distance(np.array(data["last"]), np.array(data["goal"]))
        print("RESULT " + json.dumps({"steps": out, "distance": d}))
    """)
    data = {"states": np.asarray(states).tolist(), "actions": np.asarray(actions).tolist(),
            "last": list(map(float, states[-1])), "goal": [math.pi, 0.0, 0.0, 0.0]}
    p = subprocess.run([sys.executable, "-c", script], input=json.dumps(data),
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    lines = [line for line in p.stdout.splitlines() if line.startswith("RESULT ")]
    return json.loads(lines[0][7:]) if lines else None


def test_a_problem_file_is_read(tmp_path):
    path = tmp_path / "swing_up.yaml"
    path.write_text(SWING_UP)
    p = db.read_problem(path)
    assert p.name == "acrobot_v0-swing_up" and p.robot == "acrobot_v0"
    assert p.start.tolist() == [0, 0, 0, 0] and p.goal.tolist() == [3.1415926, 0, 0, 0]
    assert p.bounds[0].tolist() == [-2.5, -2.5] and p.obstacles == []


@pytest.mark.parametrize("change, needle", [
    (lambda t: t.replace("acrobot_v0\n", "unicycle1_v0\n"), "robot type 'unicycle1_v0'"),
    (lambda t: t.replace("start: [0, 0, 0, 0]", "start: [0, 0, 0]"), "robots[0].start"),
    (lambda t: t.replace("goal: [3.1415926, 0, 0, 0]", "goal: [.nan, 0, 0, 0]"), "finite"),
    (lambda t: t.replace("environment:", "world:"), "missing field 'environment'"),
    (lambda t: t.replace("obstacles: []", "obstacles: [{type: cone}]"), "box or a sphere"),
    (lambda t: t + "name: twice\n", "given twice"),
    (lambda t: "[1, 2", "not YAML"),
])
def test_a_bad_problem_file_is_one_line(tmp_path, change, needle):
    path = tmp_path / "bad.yaml"
    path.write_text(change(SWING_UP))
    with pytest.raises(rd.ParameterError, match=None) as err:
        db.read_problem(path)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_the_euler_step_is_dynobench_s():
    """Our rollout's steps against Dynobench's own stepOut at random states and torques
    (angles wrapped the same way); 1e-12: the same formula, evaluated in another order."""
    from resarm_drake.arms.armfile import FILES
    arm = rd.load_arm(str(FILES / "acrobot_v0.yaml"))
    P = pack_params(arm.params)
    rng = np.random.default_rng(0)
    states = np.c_[rng.uniform(-math.pi, math.pi, (50, 2)), rng.uniform(-8.0, 8.0, (50, 2))]
    actions = rng.uniform(-10.0, 10.0, (50, 1))
    theirs = _dynobench_steps(states, actions)
    if theirs is None:
        pytest.skip("Dynobench's pip package is not installed (pip install '.[test]')")
    ours = [db.rollout(P, x, u)[1] for x, u in zip(states, actions)]
    for a, b in zip(ours, theirs["steps"]):
        d = np.abs(np.asarray(a) - b)
        d[:2] = np.minimum(d[:2], 2.0 * math.pi - d[:2])  # the wrap's seam
        assert np.max(d) <= 1e-12
    assert db.distance(states[-1], np.array([math.pi, 0, 0, 0])) == \
        pytest.approx(theirs["distance"], abs=1e-12)


def test_a_solution_written_reads_back_and_reruns_open_loop(tmp_path):
    """A written solution's actions, rerun open loop at their printed precision, give its
    states back exactly (every number printed in full)."""
    path = tmp_path / "swing_up.yaml"
    path.write_text(SWING_UP)
    problem = db.read_problem(path)
    arm = db.load_robot(problem)
    P = pack_params(arm.params)
    actions = np.random.default_rng(1).uniform(-10.0, 10.0, 80)
    states = db.rollout(P, problem.start, actions)
    sol = db.Solution(problem, "success", actions, states, db.check(problem, arm, actions),
                      [], None, 0.0, [])
    out = db.write_solution(sol, tmp_path / "solution.yaml")
    xs, us = db.read_solution(out)
    assert np.array_equal(us[:, 0], actions) and np.array_equal(xs, states)
    assert np.array_equal(db.rollout(P, problem.start, us[:, 0]), xs)


SWING_DOWN_EASY = SWING_UP.replace("acrobot_v0-swing_up", "acrobot_v0-swing_down_easy") \
    .replace("start: [0, 0, 0, 0]", "start: [1.55, 0, 0, 0]") \
    .replace("goal: [3.1415926, 0, 0, 0]", "goal: [0, 0, 0, 0]")


@pytest.mark.slow
def test_a_solution_that_dynobench_s_model_accepts(tmp_path):
    """resarm plan --problem on the half swing down (defaults, 60 s): its solution file, read
    back, follows Dynobench's own step (its pip package) and ends within its checker's goal
    distance, the bounds kept."""
    problem = tmp_path / "swing_down_easy.yaml"
    problem.write_text(SWING_DOWN_EASY)
    p = subprocess.run([sys.executable, "-m", "resarm_drake.cli", "plan", "--problem",
                        str(problem), "--json", "--out", str(tmp_path / "run")],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout)
    assert out["status"] == "success"
    xs, us = db.read_solution(out["solution"])
    assert np.max(np.abs(us)) <= 10.0 and np.max(np.abs(xs[:, 2:])) <= 8.0
    assert len(us) == out["steps"] and out["duration"] == pytest.approx(0.01 * len(us))
    theirs = _dynobench_steps(xs[:-1], us)
    if theirs is None:
        pytest.skip("Dynobench's pip package is not installed (pip install '.[test]')")
    jumps = []
    for a, b in zip(theirs["steps"], xs[1:]):
        d = np.abs(np.asarray(a) - b)
        d[:2] = np.minimum(d[:2], 2.0 * math.pi - d[:2])
        jumps.append(float(np.max(d)))
    assert max(jumps) <= 1e-9  # Dynobench's checker allows 1e-2
    assert db.distance(xs[-1], np.zeros(4)) <= db.GOAL_TOL


def test_plan_takes_a_problem_file(tmp_path):
    path = tmp_path / "swing_down_easy.yaml"
    path.write_text(SWING_DOWN_EASY)
    # a budget too short for a solution: the answer is no_solution, with what was tried
    sol = rd.plan(problem=str(path), time_budget=1.0, seed=0)
    assert isinstance(sol, db.Solution) and sol.status == "no_solution"
    assert sol.problem.name == "acrobot_v0-swing_down_easy"
    with pytest.raises(rd.ParameterError, match="time_budget and seed only"):
        rd.plan("ra2", problem=str(path))
    with pytest.raises(rd.ParameterError, match="time_budget and seed only"):
        rd.plan(problem=str(path), iterations=5)
    with pytest.raises(rd.ParameterError, match="needs an arm"):
        rd.plan()
