"""The ``resarm`` command line: JSON contract, plots, and bad input -> exit 2 with one line."""

import json
import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "resarm_drake.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_optimal_json_default_ra1():
    p = run("optimal", "--arm", "ra1", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in ("arm", "start", "goal", "status", "duration", "segments", "final_state", "wall_s"):
        assert key in out
    assert out["arm"] == "ra1" and out["status"] == "success"
    assert out["start"] == [-0.88, 0.0] and out["goal"] == [0.88, 0.0]
    assert out["duration"] == pytest.approx(0.3290, abs=5e-5)  # thesis 5.3.3
    assert [s["torque"][0] > 0 for s in out["segments"]] == [True, False]
    assert sum(s["duration"] for s in out["segments"]) == pytest.approx(out["duration"], rel=1e-12)
    assert out["verified"] is True


def test_optimal_linear1_with_plot(tmp_path):
    png = tmp_path / "lin.png"
    p = run("optimal", "--arm", "linear1", "--start", "-0.5", "2", "--goal", "0.7", "-1",
            "--json", "--plot", str(png))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["status"] == "success" and out["steering"] == "analytic"
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_optimal_text_output_mentions_verification():
    p = run("optimal", "--arm", "ra1", "--steering", "approx-analytic")
    assert p.returncode == 0, p.stderr
    assert "approximation error on the real dynamics" in p.stdout


def test_infeasible_exits_1_with_status():
    p = run("optimal", "--arm", "linear1", "--start", "1.0", "12", "--goal", "0.5", "0", "--json")
    assert p.returncode == 1
    out = json.loads(p.stdout)
    assert out["status"] == "infeasible" and out["duration"] is None and out["segments"] == []


@pytest.mark.parametrize("args, needle", [
    (["--arm", "ra1", "--start", "2", "0"], "joint limits"),
    (["--arm", "ra1", "--goal", "0", "nan"], "not a finite number"),
    (["--arm", "ra1", "--start", "0.1"], "needs 2 values"),
    (["--arm", "nope"], "unknown arm"),
    (["--arm", "ra1", "--steering", "analytic"], "does not apply"),
    (["--arm", "ra1", "--start", "0", "abc"], "not a number"),
    (["--arm", "linear1", "--goal", "0", "30"], "velocity bounds"),
    (["--arm", "ra1", "--plot", "out.jpg"], ".png"),
])
def test_bad_input_exit_2_one_line(args, needle):
    p = run("optimal", *args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert needle in lines[0] and "Traceback" not in p.stderr


def test_optimal_ra2_all_json(tmp_path):
    png = tmp_path / "ra2.png"
    p = run("optimal", "--arm", "ra2", "--all", "--json", "--plot", str(png))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["arm"] == "ra2" and out["status"] == "success" and out["verified"] is True
    assert out["start"] == [-0.88, 0.0, 0.0, 0.0] and out["goal"] == [0.88, 0.0, 0.0, 0.0]
    assert out["motion"] == "push"
    assert len(out["segments"]) == 4 and all(len(s["torque"]) == 2 for s in out["segments"])
    motions = {o["motion"] for o in out["local_optima"]}
    assert motions == {"push", "pull"}
    assert all(o["verified"] for o in out["local_optima"])
    assert out["local_optima"][0]["duration"] == pytest.approx(out["duration"], rel=1e-9)
    assert png.stat().st_size > 10_000


def test_collocate_agrees_with_bang_bang():
    """Issue 4: collocation and the bang-bang optimum agree on the default problem.

    Measured -0.04 % at 41 knots (-0.11 % at 61; README): the smoothed friction's lead.
    The bound 0.3 % leaves room for SNOPT's tolerances and is still far below the 2.4 %
    between the push and pull optima, so a wrong local optimum fails it.
    """
    p = run("collocate", "--arm", "ra2", "--knots", "41", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["success"] is True
    assert abs(out["difference_pct"]) <= 0.3
    assert len(out["off_limit_share"]) == 2 and 0.0 <= out["off_limit_share_any"] <= 1.0
    assert out["resim_within_limits"] is True
    assert len(out["times"]) == 41 and out["times"][-1] == pytest.approx(out["duration"])


@pytest.mark.parametrize("args, needle", [
    (["collocate", "--knots", "3"], "--knots"),
    (["collocate", "--friction-width", "0"], "--friction-width"),
    (["collocate", "--start", "0", "0"], "needs 4 values"),
    (["collocate", "--obstacle", "0.5", "-0.6", "0.05"], "start state collides"),
    (["collocate", "--obstacle", "0.9", "0", "-0.1"], "radius must be >= 0"),
    (["collocate", "--init-from", "no_such_result.json"], "--init-from"),
    (["optimal", "--arm", "ra1", "--all"], "--all"),
    (["optimal", "--arm", "ra2", "--start", "0", "3", "0", "0"], "joint limits"),
])
def test_two_dof_bad_input_exit_2(args, needle):
    p = run(*args)
    assert p.returncode == 2, p.stdout
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr


def test_collocate_around_an_obstacle_json():
    """An obstacle the unobstructed optimum cuts into: cleared at the knots, and slower."""
    p = run("collocate", "--knots", "41", "--obstacle", "0.9", "0", "0.23", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["success"] and out["obstacles"] == [[0.9, 0.0, 0.23]]
    assert out["duration"] > out["bang_bang_duration"]
    # the knots are clear (test_collision checks that the knot constraints imply it); between
    # knots a straight chord of the largest point travel l would dip at most l^2 / (8 rho)
    import numpy as np

    import resarm_drake as rd
    arm = rd.load_arm("ra2")
    pts = np.array([arm.link_points(x[:2]) for x in out["states"]])
    travel = np.max(np.linalg.norm(np.diff(pts, axis=0), axis=2))
    assert out["min_clearance_m"] >= -travel ** 2 / (8 * (0.23 + 0.05))


def test_the_gap_to_the_optimum_never_prints_as_minus_zero():
    """A path 3 microseconds below the unobstructed optimum (a Ctrl-C run's polished push,
    0.521372 against 0.521375 s) printed "-0.00 %": the gap now keeps four decimals where
    two would round it to zero, and two otherwise."""
    from resarm_drake.cli import _gap_pct

    assert _gap_pct(0.521372, 0.521375) == "-0.0006 %"
    assert _gap_pct(0.534396, 0.521375) == "+2.50 %"
    assert _gap_pct(0.521375, 0.521375) == "+0.00 %"
    assert _gap_pct(0.521400, 0.521375) == "+0.0048 %"


def test_the_collocation_difference_keeps_its_sign_readable():
    """``resarm collocate``'s difference to the bang-bang optimum: three decimals, or five
    where three would print "-0.000 %"."""
    from resarm_drake.cli import _signed_pct

    assert _signed_pct(0.0421, 3) == "+0.042 %"
    assert _signed_pct(-0.0001, 3) == "-0.00010 %"
    assert _signed_pct(0.0, 3) == "+0.000 %"
    assert _signed_pct(-1.5) == "-1.50 %"


def test_the_plan_request_is_typed_and_its_flags_override_the_scene(tmp_path):
    """plan_request: a PlanRequest whose fields come from the scene file unless a flag gives
    them (the arm, the goal, the obstacles and a setting here)."""
    from resarm_drake import cli
    from resarm_drake.collision import Obstacle

    scene = tmp_path / "scene.yaml"
    scene.write_text("arm: ra2\nstart: [-0.88, 0, 0, 0]\ngoal: [0.88, 0, 0, 0]\n"
                     "obstacles: [[0.8, 0.0, 0.2]]\nsettings: {neighbors: 5, seed: 3}\n")
    parser = cli._build_parser()
    req = cli.plan_request(parser.parse_args(["plan", "--scene", str(scene)]))
    assert isinstance(req, cli.PlanRequest)
    assert req.arm == "ra2" and req.start == [-0.88, 0, 0, 0] and req.preset is None
    assert req.obstacles == [Obstacle(0.8, 0.0, 0.2)]
    assert req.settings["neighbors"] == 5 and req.settings["seed"] == 3
    req = cli.plan_request(parser.parse_args(
        ["plan", "--scene", str(scene), "--goal", "0.5", "0", "0", "0", "--obstacle", "0.5", "0.1",
         "0.1", "--seed", "7"]))
    assert req.goal == [0.5, 0.0, 0.0, 0.0] and req.start == [-0.88, 0, 0, 0]
    assert req.obstacles == [Obstacle(0.5, 0.1, 0.1)]
    assert req.settings["seed"] == 7 and req.settings["neighbors"] == 5


@pytest.mark.parametrize("entry", [["-m", "resarm_drake"], ["-m", "resarm_drake.cli"]])
def test_a_signal_while_the_command_imports_drake_exits_130_with_one_line(entry):
    # the package imports nothing of weight: the command records the signal before Drake's
    # import (a second or more), which is where 0.3 s after the start falls
    import signal
    import time
    p = subprocess.Popen([sys.executable, *entry, "optimal", "--arm", "ra1", "--json"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert err.strip() == "resarm: interrupted", err
    assert json.loads(out)["interrupted"] is True


def test_importing_the_package_loads_no_drake_and_leaves_the_signals_alone():
    code = ("import signal, sys; import resarm_drake as rd; "
            "print('pydrake' in sys.modules, signal.getsignal(signal.SIGINT) is "
            "signal.default_int_handler, rd.load_arm('ra1').name)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["False", "True", "ra1"]
