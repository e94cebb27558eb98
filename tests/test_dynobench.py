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
    return _in_dynobench_process(script, data)


def _in_dynobench_process(script, data):
    """What ``script`` prints after "RESULT " (JSON), run in a fresh interpreter with
    ``data`` (JSON) on its stdin: Dynobench's C++ prints to stdout, and its libraries stay
    apart from Drake's."""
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
    (lambda t: t.replace("obstacles: []", "obstacles: [{type: box, center: [1, 1], "
                         "size: [0.5, 0]}]"), "size must be positive"),
    (lambda t: t.replace("obstacles: []", "obstacles: [{type: box, center: [1, 1, 0], "
                         "size: [0.5, 0.5]}]"), "center must be a list of 2 numbers"),
    (lambda t: t.replace("obstacles: []", "obstacles: [{type: sphere, center: [1, 1], "
                         "size: [0.5, 0.5]}]"), "size must be a list of 1 numbers"),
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


SWING_UP_OBS_HARD = SWING_UP.replace("obstacles: []", """obstacles:
    - {type: box, center: [-1.4, 1.4], size: [.5, .5]}
    - {type: box, center: [1.4, 1.4], size: [.5, .5]}""")


def _dynobench_clearances(problem_file, states):
    """Dynobench's own distance (FCL) between its link boxes and the problem's obstacles at
    each of ``states`` (a child process, as ``_dynobench_steps``); None without the
    package."""
    script = textwrap.dedent("""
        import json, sys
        import numpy as np
        try:
            import dynobench
        except ImportError:
            print(json.dumps(None)); sys.exit(0)
        data = json.loads(sys.stdin.read())
        m = dynobench.robot_factory_with_env(dynobench.PKGDIR + "models/acrobot_v0.yaml",
                                             data["problem"])
        col, out = dynobench.CollisionOut(), []
        for x in data["states"]:
            m.collision_distance(np.array(x), col)
            out.append(float(col.distance))
        print("RESULT " + json.dumps(out))
    """)
    return _in_dynobench_process(script, {"problem": str(problem_file),
                                          "states": np.asarray(states).tolist()})


def test_the_link_boxes_clearance_is_dynobench_s(tmp_path):
    """Our exact distance between the link boxes and the obstacle boxes against Dynobench's
    (FCL's) at random poses: the same sign at each, and the same value where apart (to
    1e-6: FCL computes in its own order, measured 2.5e-7)."""
    path = tmp_path / "swing_up_obs_hard.yaml"
    path.write_text(SWING_UP_OBS_HARD)
    problem = db.read_problem(path)
    arm = db.load_robot(problem)
    rng = np.random.default_rng(2)
    states = np.c_[rng.uniform(-math.pi, math.pi, (1000, 2)), np.zeros((1000, 2))]
    theirs = _dynobench_clearances(path, states)
    if theirs is None:
        pytest.skip("Dynobench's pip package is not installed (pip install '.[test]')")
    lengths, obs = db.link_lengths(arm), db.obstacle_arrays(problem)
    ours = [db.link_boxes_clear(lengths, obs, [x]) for x in states]
    assert sum(t < 0 for t in theirs) > 20 and sum(t > 0 for t in theirs) > 20  # both kinds
    for a, b in zip(ours, theirs):
        assert (a > 0) == (b > 0)
        if b > 0:
            assert a == pytest.approx(b, abs=1e-6)


def test_the_link_boxes_clearance_from_a_disc_is_exact():
    """A sphere obstacle (a disc in the arm's plane): the link boxes' distance from it
    against a brute force over points filling the boxes (spacing 1 mm: the brute force's
    nearest point lies within 0.71 mm of the true one)."""
    obs = np.array([[1.0, 0.9, 0.6, 0.15, 0.15]])
    lengths = np.array([1.0, 1.0])
    rng = np.random.default_rng(4)
    along, across = np.meshgrid(np.linspace(0.0, 1.0, 1001), np.linspace(-0.05, 0.05, 101))
    for q1, q2 in rng.uniform(-math.pi, math.pi, (30, 2)):
        best = math.inf
        pivot = np.zeros(2)
        for angle in (q1, q1 + q2):
            u = np.array([math.sin(angle), -math.cos(angle)])
            n = np.array([-u[1], u[0]])
            pts = pivot + along.reshape(-1, 1) * u + across.reshape(-1, 1) * n
            best = min(best, float(np.min(np.hypot(pts[:, 0] - 0.9, pts[:, 1] - 0.6))) - 0.15)
            pivot = pivot + u
        ours = db.link_boxes_clear(lengths, obs, [[q1, q2, 0.0, 0.0]])
        if best > 1e-3:
            assert ours == pytest.approx(best, abs=1e-3)
        else:  # touching or inside: ours says so
            assert ours <= 1e-3


def test_the_transcription_s_clearance_keeps_the_boxes_clear(tmp_path):
    """Where the transcription's clearance constraint holds, the link boxes are clear (the
    capsule around each axis holds its box); its Jacobian against central differences."""
    path = tmp_path / "swing_up_obs_hard.yaml"
    path.write_text(SWING_UP_OBS_HARD)
    problem = db.read_problem(path)
    lengths, obs = db.link_lengths(db.load_robot(problem)), db.obstacle_arrays(problem)
    points = db._axis_points(lengths)
    rng = np.random.default_rng(3)
    held = 0
    for q in rng.uniform(-math.pi, math.pi, (2000, 2)):
        z = np.array([q[0], q[1], 0.0, 0.0])
        g, _ = db._block_clearance(z, lengths, obs, 1, points)
        if g.min() >= 0.0:
            held += 1
            # each axis point keeps half the width, half the spacing and the margin: the
            # whole axis keeps half the width and the margin, its box the margin
            assert db.link_boxes_clear(lengths, obs, [z]) >= db.CLEARANCE_MARGIN - 1e-12
    assert held > 500
    z = np.array([2.0, 0.7, 1.0, -1.0, -0.4, 2.9, 0.0, 0.0])  # two states of a block
    g, J = db._block_clearance(z, lengths, obs, 2, points)
    for i in range(8):
        e = np.zeros(8)
        e[i] = 1e-7
        fd = (db._block_clearance(z + e, lengths, obs, 2, points)[0]
              - db._block_clearance(z - e, lengths, obs, 2, points)[0]) / 2e-7
        # smooth away from the closest point's switch: central differences to 1e-6
        np.testing.assert_allclose(J[:, i], fd, atol=1e-6)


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


@pytest.mark.slow
def test_a_swing_up_between_two_obstacles_is_clear_in_dynobench_s_model(tmp_path):
    """resarm plan --problem on the swing-up between two boxes (defaults, 60 s): a solution,
    its link boxes clear of both at every state by our exact distance and by Dynobench's."""
    problem = tmp_path / "swing_up_obs_hard.yaml"
    problem.write_text(SWING_UP_OBS_HARD)
    p = subprocess.run([sys.executable, "-m", "resarm_drake.cli", "plan", "--problem",
                        str(problem), "--json", "--out", str(tmp_path / "run")],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout)
    assert out["status"] == "success" and out["clearance_m"] > 0.0
    xs, us = db.read_solution(out["solution"])
    assert db.distance(xs[-1], np.array([math.pi, 0, 0, 0])) <= db.GOAL_TOL
    theirs = _dynobench_clearances(problem, xs)
    if theirs is None:
        pytest.skip("Dynobench's pip package is not installed (pip install '.[test]')")
    assert min(theirs) > 0.0 and min(theirs) == pytest.approx(out["clearance_m"], abs=1e-6)


def test_a_signal_during_a_problem_s_run_exits_130_with_its_json(tmp_path):
    """SIGINT while ``resarm plan --problem`` transcribes: exit 130, one line, strict JSON
    that says interrupted (the best solution so far, if any, kept)."""
    import signal
    import time
    path = tmp_path / "swing_down_easy.yaml"
    path.write_text(SWING_DOWN_EASY)
    p = subprocess.Popen([sys.executable, "-m", "resarm_drake.cli", "plan", "--problem",
                          str(path), "--json", "--time-budget", "60"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    for line in p.stderr:  # the first program has started once the descent reports a step
        if "[resarm plan]" in line:
            break
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err[-2000:]
    data = json.loads(out)
    assert data["interrupted"] is True and "Traceback" not in err
    assert data["status"] in ("interrupted", "success")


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
