"""Every CLI flag with bad values: exit 2, one line on stderr, no traceback, nothing on stdout.

The values are those a user mistypes: NaN, +-inf, huge, negative (where a
flag takes no negative value), the wrong count of values and the wrong type.
The commands run in this process (``main(argv)``); each bad value must be
refused before any work starts, so every case takes well under a second.
Also the typed errors of the API behind those flags.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from resarm_drake.cli import EXIT_USAGE, main
from resarm_drake.errors import ParameterError, ResarmError

NONFINITE = ("nan", "inf", "-inf")
#: Bad values of a flag taking one number; "neg" flags also refuse negatives and zero.
NUMBER = NONFINITE + ("1e308", "abc", "")
COUNT = NONFINITE + ("-1", "0", "2.5", "1e3", "abc", "10000000000000")


def _cases():
    cases = []

    def add(cmd, flag, values, extra=()):
        for v in values:
            argv = [cmd, *extra, *flag] + ([] if v is None else (v if isinstance(v, list) else [v]))
            cases.append(pytest.param(argv, id=" ".join(argv[:1] + argv[len(extra) + 1:])[:80]))

    state = [["nan", "0"], ["inf", "0"], ["0", "-inf"], ["1e308", "0"], ["0", "1e308"],
             ["0"], ["0", "0", "0"], ["abc", "0"], None]
    for cmd in ("optimal", "collocate", "plan"):
        arm = ["--arm", "ra1"]
        add(cmd, ["--start"], state, arm)
        add(cmd, ["--goal"], state, arm)
        add(cmd, ["--arm"], ["xyz", "", "RA1", None])
    add("optimal", ["--steering"], ["xyz", "analytic", None], ["--arm", "ra1"])
    for cmd in ("optimal", "collocate"):
        add(cmd, ["--plot"], ["/nonexistent-folder/x.png", "x.pdf", "/", None])
    add("collocate", ["--knots"], COUNT + ("4", "100000"))
    add("collocate", ["--friction-width"], NUMBER + ("-1", "0", "2"))
    add("collocate", ["--init"], ["xyz"])
    add("collocate", ["--init-from"], ["/nonexistent.json"])
    ra2 = ["--arm", "ra2"]
    obstacle = [["nan", "0", "0.1"], ["0.8", "inf", "0.1"], ["0.8", "0", "-inf"],
                ["1e308", "0", "0.1"], ["0.8", "0", "1e308"], ["0.8", "0", "-0.1"],
                ["0.8", "0"], ["abc", "0", "0.1"], ["0", "0", "0.1"]]
    add("collocate", ["--obstacle"], obstacle, ra2)
    add("plan", ["--obstacle"], obstacle, ra2)
    for cmd in ("plan", "collocate"):  # one-dof: no obstacles
        add(cmd, ["--obstacle"], [["0.8", "0", "0.1"]], ["--arm", "ra1"])
    add("plan", ["--iterations"], COUNT)
    add("plan", ["--time-budget"], NUMBER + ("-1", "0", "1e7"))
    add("plan", ["--neighbors"], COUNT)
    add("plan", ["--cutoff"], ("nan", "-inf", "1e308", "abc", "-1", "0"))
    add("plan", ["--goal-bias"], NUMBER + ("-0.1", "1.5"))
    add("plan", ["--velocity-weight"], NUMBER + ("-1", "0", "1e4"))
    add("plan", ["--estimate-margin"], NUMBER + ("-1", "1e4"))
    add("plan", ["--path-bias"], NUMBER + ("-0.1", "1", "1.5"))
    add("plan", ["--seed"], ("nan", "inf", "-1", "2.5", "abc", str(2 ** 64), ""))
    add("plan", ["--region"], [["nan", "1", "-1", "1"], ["-1", "inf", "-1", "1"],
                               ["-1", "1", "-1"], ["1", "-1", "-1", "1"],
                               ["-1e308", "1e308", "-1", "1"], ["a", "1", "-1", "1"]],
        ["--arm", "ra1"])
    for flag in ("--variant", "--connect", "--metric", "--polish"):
        add("plan", [flag], ["xyz", None])
    add("plan", ["--preset"], ["xyz", "thesis-6.9c"], ["--arm", "ra1"])  # unknown / other arm
    add("plan", ["--steering"], ["xyz", "approx-analytic"], ra2)
    add("plan", ["--out"], ["/dev/null/run", "/proc/version"])
    add("plan", ["--resume"], ["/nonexistent-run", None])
    add("plan", ["--checkpoint-every"], NUMBER + ("-1", "0"), ["--out", "/tmp/never-written"])
    add("plan", ["--checkpoint-every", "5"], [None])  # without --out
    add("plan", ["--overwrite"], [None])  # without --out
    add("plan", ["--scene"], ["/nonexistent.yaml"])
    add("plan", ["--goal", "-0.88", "0"], [None], ["--arm", "ra1"])  # goal == start
    add("plan", ["--iterations", "5", "--time-budget"], ["5"])  # one budget only
    return cases


def _run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("argv", _cases())
def test_bad_flag_value_is_one_line_and_exit_2(argv, capsys):
    code, out, err = _run(argv, capsys)
    assert code == EXIT_USAGE, (code, err)
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    # argparse prints a usage line before its one-line error; ours print one line
    assert len(lines) in (1, 2) and "error" in lines[-1], err
    if len(lines) == 2:
        assert lines[0].startswith("usage:"), err
    assert out == ""


def _scene(tmp_path, text):
    p = tmp_path / "scene.yaml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("text", [
    "arm: ra2\nstart: [nan, 0, 0, 0]\n",
    "arm: ra2\nstart: [.nan, 0, 0, 0]\n",
    "arm: ra2\ngoal: [abc, 0, 0, 0]\n",
    "arm: ra2\nobstacles: [[.inf, 0, 0.2]]\n",
    "arm: ra2\nobstacles: [[0.8, 0]]\n",
    "arm: ra2\nobstacles: [[0.8, x, 0.2]]\n",
    "arm: ra2\nsettings: {time_budget: .inf}\n",
    "arm: ra2\nsettings: {neighbors: 2.5}\n",
    "arm: ra2\nsettings: {neighbors: abc}\n",
    "arm: ra2\nsettings: {seed: -1}\n",
    "arm: ra2\nsettings: {velocity_weight: .nan}\n",
    "arm: ra2\nsettings: {region: [[0, 0], [1]]}\n",
    "arm: ra2\nsettings: {region: abc}\n",
    "arm: ra2\nsettings: {no_such_setting: 1}\n",
    "arm: ra2\nsettings: {polish: maybe}\n",
    "arm: ra2\nsettings: [1, 2]\n",
    "arm: ra2\nunknown_key: 1\n",
    "[1, 2, 3]\n",
    "arm: [ra2\n",
    "arm: ra2\nobstacles: [[0.8, 0, 0.2]]\nobstacles: []\n",  # a key twice
    "arm: ra2\nsettings: {time_budget: 2, iterations: 50}\n",  # two budgets
    "arm: ra2\nsettings: {time_budget: '2'}\n",
    "arm: ra2\nsettings: {preset: thesis-6.5}\n",  # the preset is the scene's own key
    "arm: ra2\npreset: [1]\n",
    "arm: 5\n",
    "arm: ra2\nstart: [true, false, 0, 0]\n",
    "arm: ra2\nobstacles: [[true, 0, 0.2]]\n",
])
def test_bad_scene_file_is_one_line_and_exit_2(tmp_path, text, capsys):
    code, out, err = _run(["plan", "--scene", _scene(tmp_path, text)], capsys)
    assert code == EXIT_USAGE, (code, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert out == ""


def test_a_scene_that_is_not_utf8_or_a_device_is_one_line(tmp_path, capsys):
    (tmp_path / "latin1.yaml").write_bytes(b"arm: ra2 # caf\xe9\n")
    (tmp_path / "zero.yaml").symlink_to("/dev/zero")
    for name, needle in (("latin1.yaml", "not UTF-8"), ("zero.yaml", "not a regular file")):
        code, out, err = _run(["plan", "--scene", str(tmp_path / name)], capsys)
        assert code == EXIT_USAGE and out == "", (code, err)
        assert len(err.strip().splitlines()) == 1 and needle in err, err


@pytest.mark.parametrize("segments", [
    [{"torque": [1.0], "duration": math.inf}],
    [{"torque": [math.nan], "duration": 0.1}],
    [{"torque": [1.0], "duration": -0.1}],
    [{"torque": [1.0, 2.0], "duration": 0.1}],
    [{"torque": "x", "duration": 0.1}],
    [],
    "abc",
])
def test_bad_init_from_file_is_one_line_and_exit_2(tmp_path, segments, capsys):
    p = tmp_path / "init.json"
    p.write_text(json.dumps({"segments": segments}))  # json writes NaN / Infinity, as users may
    code, out, err = _run(["collocate", "--arm", "ra1", "--init-from", str(p)], capsys)
    assert code == EXIT_USAGE, (code, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_api_settings_refuse_nonfinite_and_fractional_values():
    from resarm_drake.planning.presets import PlannerConfig
    from resarm_drake.planning.rrt_star import RRTStarSettings
    bad = [dict(iterations=2.5), dict(iterations=0), dict(neighbors=1.5), dict(neighbors=True),
           dict(time_budget=math.nan, iterations=None), dict(time_budget=math.inf, iterations=None),
           dict(cutoff=math.nan), dict(cutoff=-1.0), dict(goal_bias=math.nan),
           dict(goal_tolerance=math.nan), dict(seed=-1), dict(seed=1.5),
           dict(estimate_margin=math.nan), dict(path_bias=math.nan), dict(path_bias=1.0),
           dict(informed="yes")]
    for kw in bad:
        with pytest.raises(ParameterError):
            RRTStarSettings(**kw)
    for kw in bad + [dict(velocity_weight=math.nan), dict(velocity_weight=math.inf),
                     dict(region=((0, 0), (1, math.nan))), dict(polish="on")]:
        kw = {k: v for k, v in kw.items() if k != "goal_tolerance"}
        if kw:
            with pytest.raises(ParameterError):
                PlannerConfig(**kw)
    with pytest.raises(ParameterError):
        PlannerConfig.from_json({"neighbors": 10, "bogus": 1})
    with pytest.raises(ParameterError):
        PlannerConfig.from_json([1, 2])


def test_api_metrics_and_propagate_refuse_nonfinite_values():
    from resarm_drake import load_arm, make_steering
    from resarm_drake.collision import Obstacle
    from resarm_drake.planning.metrics import ComplexPenalty, ScaledEuclidean, make_metric
    for w in (math.nan, math.inf, 0.0, -1.0, "0.1"):
        with pytest.raises(ParameterError):
            ScaledEuclidean(2, w)
    with pytest.raises(ParameterError):
        ComplexPenalty(2, 0.1, angle_max=math.nan)
    with pytest.raises(ParameterError):
        make_metric("xyz", 2)
    steer = make_steering(load_arm("ra1"), "bang-bang")
    x = np.array([-0.5, 0.0])
    for d in (math.nan, math.inf, -0.1):
        with pytest.raises(ParameterError):
            steer.propagate(x, [[1.0]], [d])
    with pytest.raises(ParameterError):
        steer.propagate(x, [[math.nan]], [0.1])
    for o in ((math.nan, 0, 0.1), (0, 0, -1), (1e300, 0, 0.1), ("a", 0, 0.1)):
        with pytest.raises(ParameterError):
            Obstacle(*o)


def test_plan_api_refuses_bad_problems_with_typed_errors(tmp_path):
    import resarm_drake as rd
    with pytest.raises(ResarmError):
        rd.plan("ra1", start=[0.88, 0], goal=[0.88, 0], iterations=3)  # start == goal
    with pytest.raises(ResarmError):
        rd.plan("ra2", steering="approx-analytic", iterations=3)
    with pytest.raises(ResarmError):
        rd.plan("ra1", iterations=3, checkpoint_every=math.nan)
    with pytest.raises(ResarmError):
        rd.plan("ra1", iterations=3, out_dir="/dev/null/x")


def test_the_api_takes_names_and_arrays_and_refuses_what_the_cli_refuses():
    """Issue 49 item 8: names where the CLI takes names, an (m, 3) array of obstacles, and a
    typed ResarmError (never a TypeError or AttributeError) for each bad argument."""
    import resarm_drake as rd
    steer = rd.make_steering("ra1", "bang-bang")
    assert steer(np.array([-0.88, 0.0]), np.array([0.88, 0.0])).success
    res = rd.collocate("ra1", [-0.88, 0.0], [0.88, 0.0], knots=11, max_iterations=5,
                       check=False)
    assert res.duration > 0
    best = rd.plan("ra2", obstacles=np.array([[0.8, 0.0, 0.2]]), iterations=3, polish=False)
    assert [(o.x, o.y, o.r) for o in best.obstacles] == [(0.8, 0.0, 0.2)]
    ra2 = rd.load_arm("ra2")
    near_start = (0.8 * math.cos(-0.88), 0.8 * math.sin(-0.88), 0.1)
    bad = [
        (lambda: rd.collocate("ra1", [-0.88, 0.0], [0.88, 0.0], knots="61"), "knots"),
        (lambda: rd.collocate("ra1", [0.3, 0.0], [0.3, 0.0], knots=11), "the same"),
        (lambda: rd.collocate(ra2, ra2.default_start, ra2.default_goal, knots=11,
                              obstacles=[near_start]), "start state collides"),
        (lambda: rd.plan("ra1", budget_start="x", iterations=3), "budget_start"),
        (lambda: rd.plan("ra1", should_stop=5, iterations=3), "should_stop"),
        (lambda: rd.plan("ra1", progress="yes", iterations=3), "progress"),
        (lambda: rd.plan("ra2", obstacles=np.zeros((2, 2)), iterations=3), "(m, 3) array"),
        (lambda: rd.make_steering("ra1", 5), "unknown steering"),
    ]
    for call, needle in bad:
        with pytest.raises(ResarmError) as err:
            call()
        assert needle in str(err.value), err.value
