"""The ``resarm`` command line.

``resarm optimal`` computes the time-optimal trajectory between two states
with one steering function and re-simulates it independently before saying
it is feasible.  Bad input exits with code 2 and a one-line message.
"""

from __future__ import annotations

if __name__ == "__main__":  # python -m resarm_drake.cli: the signals recorded from here on
    from resarm_drake import _early_signals as _first
    _first.install()

import argparse  # noqa: E402
import contextlib  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import NamedTuple  # noqa: E402

import numpy as np  # noqa: E402

from .errors import ResarmError  # noqa: E402
from .files import SCHEMA_VERSION, strict_json, versions  # noqa: E402

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
#: ``resarm plan`` stopped by Ctrl-C / SIGTERM; its best path so far is printed and saved.
EXIT_INTERRUPTED = 130
ONE_DOF_ARMS = ("linear1", "ra1")
ALL_ARMS = ("linear1", "ra1", "ra2")


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors on one line and exits 2."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


class _ArmAction(argparse.Action):
    """Store --arm and remember that it was given (a scene file's arm yields to it)."""

    def __call__(self, parser, namespace, values, option_string=None):
        namespace.arm = values
        namespace.arm_given = True


class UsageError(ResarmError):
    """A command-line setting is invalid."""


def _cutoff(text):
    if text.strip().lower() in ("none", "inf", "off"):
        return math.inf
    value = _finite_float(text)
    if isinstance(value, float) and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _finite_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _integer(text):
    try:
        return int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _add_problem_args(parser, default_arm):
    """--arm, --start and --goal, the same for every command."""
    parser.add_argument("--arm", default=default_arm,
                        metavar="{" + ",".join(ALL_ARMS) + ",FILE.yaml}", action=_ArmAction,
                        help=f"a built-in arm or an arm file (docs/arms.md; default "
                             f"{default_arm})")
    parser.set_defaults(arm_given=False)
    parser.add_argument("--start", nargs="+", type=_finite_float, metavar="X",
                        help="start state: angles [rad] then speeds [rad/s] (default: the "
                             "arm file's default_start; the built-in arms: -0.88 0 ...)")
    parser.add_argument("--goal", nargs="+", type=_finite_float, metavar="X",
                        help="goal state (default: the arm file's default_goal; the built-in "
                             "arms: 0.88 0 ...)")


def _build_parser():
    parser = _Parser(prog="resarm", description="Time-optimal trajectories of the Resonating Arm.")
    from . import __version__
    parser.add_argument("--version", action="version", version=f"resarm_drake {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    opt = sub.add_parser(
        "optimal", help="time-optimal trajectory between two states (standalone steering)",
        description="Compute the time-optimal trajectory from --start to --goal with one "
                    "steering function, re-simulate it with an accurate independent integrator "
                    "and report it.  Default problem: the arm's default start and goal.")
    _add_problem_args(opt, "ra1")
    opt.add_argument("--all", action="store_true",
                     help="ra2: report every feasible local optimum found (push and pull)")
    opt.add_argument("--steering", default=None,
                     help="analytic | approx-analytic | bang-bang (default: analytic for "
                          "linear1, bang-bang for ra1)")
    opt.add_argument("--json", action="store_true", help="print one JSON object")
    opt.add_argument("--plot", metavar="FILE.png", help="draw the trajectory in state space")
    opt.add_argument("--csv", metavar="FILE.csv",
                     help="write t, states and torques at 1 ms (from the re-simulation)")
    _add_animation_args(opt)
    opt.set_defaults(func=cmd_optimal)

    co = sub.add_parser(
        "collocate", help="minimum-time DirectCollocation reference (thesis 6.3.3, GPOPS's role)",
        description="Minimum-time trajectory by Drake DirectCollocation on the plant with the "
                    "spring and a smoothed Coulomb friction; compared with the bang-bang optimum "
                    "and re-simulated open loop on the true non-smooth model.")
    _add_problem_args(co, "ra2")
    co.add_argument("--init", default="bang-bang", choices=("bang-bang", "linear"),
                    help="initial trajectory: the bang-bang optimum or a straight line")
    co.add_argument("--knots", type=_integer, default=None, metavar="N",
                    help="knot points (default 61, 5 to 2000)")
    co.add_argument("--friction-width", type=_finite_float, default=None, metavar="W",
                    help="smoothing width of tanh(y / W) Coulomb friction [rad/s] (default "
                         "0.05, at most 1)")
    co.add_argument("--obstacle", nargs=3, type=_finite_float, action="append",
                    metavar=("X", "Y", "R"),
                    help="a round obstacle kept clear at every knot (centre x front, y right, "
                         "radius [m], + 0.05 m margin); repeatable")
    co.add_argument("--init-from", metavar="RESULT.json",
                    help="start from the segments of a saved result (e.g. resarm plan's "
                         "result.json) instead of the bang-bang optimum")
    co.add_argument("--json", action="store_true", help="print one JSON object")
    co.add_argument("--plot", metavar="FILE.png", help="draw states and torques against time")
    co.add_argument("--csv", metavar="FILE.csv",
                    help="write t, states and torques at 1 ms of the open-loop re-simulation of "
                         "the collocation's 1 ms input hold")
    _add_animation_args(co, " (the open-loop re-simulation of its 1 ms input hold)")
    co.set_defaults(func=cmd_collocate)

    pl = sub.add_parser(
        "plan", help="RRT* planning between two states, polished to a verified local optimum",
        description="Grow an RRT* tree from --start towards --goal, polish the best path of each "
                    "homotopy class to a local optimum on the true model, and report the best "
                    "verified trajectory.  With no flag the arm's measured best settings are used "
                    "(--show-settings prints them); --preset NAME runs a thesis settings table.")
    _add_problem_args(pl, "ra1")
    pl.add_argument("--scene", metavar="FILE.yaml",
                    help="problem and settings from a YAML file (arm, start, goal, obstacles, "
                         "preset, settings); flags given on the command line override it")
    pl.add_argument("--problem", metavar="FILE.yaml",
                    help="a Dynobench problem file (robot acrobot_v0): solved on Dynobench's "
                         "own Euler model (0.01 s steps); --out DIR writes solution.yaml in "
                         "Dynobench's format (docs/benchmarks.md)")
    pl.add_argument("--preset", default=None, metavar="NAME",
                    help="a thesis settings table: thesis-4.4, thesis-5.5, thesis-6.5, thesis-6.6, "
                         "thesis-6.9c, thesis-6.9d (default: the measured best settings per arm)")
    pl.add_argument("--show-settings", action="store_true",
                    help="print the resolved settings as JSON and exit")
    pl.add_argument("--steering", default=None)
    budget = pl.add_mutually_exclusive_group()
    budget.add_argument("--iterations", type=_integer, help="number of iterations")
    budget.add_argument("--time-budget", type=_finite_float, metavar="S",
                        help="wall-clock budget [s] from the command's start (default: ra2 60, ra1 30, "
                             "linear1 5)")
    pl.add_argument("--neighbors", type=_integer, default=None, metavar="K", help="k nearest (default 50)")
    pl.add_argument("--cutoff", type=_cutoff, default=None, metavar="D",
                    help="cutoff distance, or 'none' (default none)")
    pl.add_argument("--goal-bias", type=_finite_float, default=None, metavar="P",
                    help="goal sampling of the standard variant (0.1)")
    pl.add_argument("--velocity-weight", type=_finite_float, default=None, metavar="W",
                    help="velocity weight of the metric, eq. 4.28 (0.1)")
    pl.add_argument("--region", nargs="+", type=_finite_float, metavar="V",
                    help="sampling region: lower then upper bound of every state component "
                         "(default: joint limits x +-12.5 rad/s; ra2 x +-12 / +-15 rad/s)")
    pl.add_argument("--seed", type=_integer, default=None, help="random seed >= 0 (default 0)")
    pl.add_argument("--informed", action="store_true", default=None,
                    help="beyond the thesis: once a solution exists, sample only states whose "
                         "admissible time bound start -> x -> goal beats it (informed RRT*)")
    pl.add_argument("--estimate-margin", type=_finite_float, default=None, metavar="S",
                    help="beyond the thesis: skip a steering program whose switch-point estimate "
                         "loses by more than S seconds")
    pl.add_argument("--path-bias", type=_finite_float, default=None, metavar="P",
                    help="beyond the thesis: once a path exists, draw this share of the samples "
                         "near the best path (default 0.5; 0: uniform, as the thesis)")
    pl.add_argument("--obstacle", nargs=3, type=_finite_float, action="append",
                    metavar=("X", "Y", "R"),
                    help="ra2: a round obstacle, centre (x front, y right) and radius [m]; "
                         "repeatable (a 0.05 m safety margin is added)")
    pl.add_argument("--variant", default=None, choices=("standard", "greedy"),
                    help="standard RRT* or the greedy variant of thesis 6.6 (default greedy)")
    pl.add_argument("--connect", default=None, choices=("nearest", "k-nearest"),
                    help="try the nearest vertex first, or all k nearest (thesis 6.5)")
    pl.add_argument("--metric", default=None,
                    choices=("euclidean", "simple-penalty", "complex-penalty"),
                    help="distance (pseudo)metric of thesis 6.8 (default: ra2 simple-penalty)")
    pl.add_argument("--polish", default=None, choices=("on", "off"),
                    help="polish the best path of each class to a verified local optimum (on)")
    pl.add_argument("--all-classes", action="store_true",
                    help="print the best polished path of every homotopy class, best first")
    pl.add_argument("--json", action="store_true", help="print one JSON object")
    pl.add_argument("--csv", metavar="FILE.csv",
                    help="write the reported path's t, states and torques at 1 ms "
                         "(from the re-simulation)")
    _add_animation_args(pl)
    pl.add_argument("--out", metavar="DIR", help="write result, tree, figures and checkpoints here")
    pl.add_argument("--overwrite", action="store_true",
                    help="with --out: replace the run that the folder holds")
    pl.add_argument("--checkpoint-every", type=_finite_float, default=None, metavar="S",
                    help="seconds between tree checkpoints in --out (default 30; the first "
                         "comes with the first solution)")
    pl.add_argument("--resume", metavar="DIR", help="grow the tree saved in DIR further")
    pl.set_defaults(func=cmd_plan)
    return parser


def _add_animation_args(p, what=""):
    p.add_argument("--html", metavar="FILE.html",
                   help="write the motion as one self-contained Meshcat animation (the arm from "
                        "its URDF, obstacles and margin, end-effector path; from the "
                        f"re-simulation{what})")
    p.add_argument("--meshcat", action="store_true",
                   help="serve that animation live in Meshcat after the answer is printed, "
                        "until Ctrl-C")


def _require_one_dof(name, command):
    """Known arms that a command does not cover yet are a usage error (unknown ones fail later)."""
    from .arms.armfile import ARMS
    if name in ARMS and name not in ONE_DOF_ARMS:
        raise UsageError(f"arm {name!r} is not supported by '{command}' yet; "
                         f"choose one of {', '.join(ONE_DOF_ARMS)}")


def _state(arm, values, default, what):
    if values is None:
        return default.copy()
    try:
        arr = np.array(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise UsageError(f"--{what} must be numbers, got {values!r}") from None
    if arr.size != arm.nx:
        raise UsageError(f"--{what} needs {arm.nx} values ({' '.join(arm.state_names())}) "
                         f"for arm {arm.name}, got {arr.size}")
    return arm.check_state(arr, f"{what} state")


def cmd_optimal(args) -> int:
    from .arms import load_arm
    from .optimal_motion import ALL_MULTISTART, optimal
    from .steering import make_steering

    arm = load_arm(args.arm)
    start = _state(arm, args.start, arm.default_start, "start")
    goal = _state(arm, args.goal, arm.default_goal, "goal")
    if args.all and arm.ndof != 2:
        raise UsageError("--all lists the local optima of the two-dof arm (ra2)")
    # --all: the thesis guess plus random starts, and every screened candidate solved
    options = {"all_optima": True, "multistart": ALL_MULTISTART} if args.all else {}
    steer = make_steering(arm, args.steering, **options)
    _check_output("plot", args.plot)
    _check_output("csv", args.csv)
    _check_output("html", args.html)
    from .steering.common import require_distinct
    require_distinct(start, goal)
    stop = args.stop
    # no warm-up solve: on an arm whose default pair is hard (a passive elbow's rest to
    # rest: seconds without an answer) it would cost more than the kernels it loads
    answer = optimal(arm, start, goal, all_optima=args.all, steer=steer, should_stop=stop)
    result = answer.result
    if stop():
        return _interrupted(args, arm, start, goal)
    out = answer.to_json(arm)
    if args.plot and result.segments:
        def draw():
            if arm.ndof == 1:
                from .plots import plot_optimal_1dof
                plot_optimal_1dof(arm, steer.fast, result, args.plot)
            else:
                from .plots import plot_motion_2dof
                others = [(f"{o['motion']} {o['duration']:.4f} s", o["_result"])
                          for o in answer.local_optima[1:]]
                plot_motion_2dof(arm, result, args.plot, others=others,
                                 title=f"{arm.name}: {out['motion']} motion, "
                                       f"{result.duration:.4f} s")
        _write_output(out, "plot", args.plot, draw)
    if args.csv and result.segments:
        _write_csv(out, args.csv, arm, start, result.segments)
    viewer = _animation(out, args, arm, start, result.segments)
    out.update(schema_version=SCHEMA_VERSION, versions=versions())
    if stop():
        return _interrupted(args, arm, start, goal)
    if args.json:
        print(strict_json(out))
    else:
        _print_summary(out, result)
    stop.clear()  # the answer is out: from here a signal ends the live view only
    _serve(viewer, stop)
    # an exact steering's answer must survive the independent re-simulation; the
    # approximate steering reports its model error instead
    ok = answer.success and "write_errors" not in out
    return EXIT_OK if ok else EXIT_FAILED


def _named_by_flag(exc, flags: dict) -> ResarmError:
    """A library error that names a parameter (its first words), named as the command's
    flag is: ``flags`` maps parameter name -> flag."""
    message = str(exc)
    for name, flag in flags.items():
        if message.startswith(name + " "):
            return UsageError(flag + message[len(name):])
    return exc


def cmd_collocate(args) -> int:
    from .arms import load_arm
    from .collocation import FRICTION_WIDTH, KNOTS
    from .steering import make_steering

    arm = load_arm(args.arm)
    start = _state(arm, args.start, arm.default_start, "start")
    goal = _state(arm, args.goal, arm.default_goal, "goal")
    _check_output("plot", args.plot)
    _check_output("csv", args.csv)
    _check_output("html", args.html)
    from .collocation import checked_problem
    # collocate's own check, here before its child process starts: bad input is one line
    try:
        arm, start, goal, knots, width, obstacles = checked_problem(
            arm, start, goal, KNOTS if args.knots is None else args.knots,
            FRICTION_WIDTH if args.friction_width is None else args.friction_width,
            args.obstacle or [])
    except ResarmError as exc:
        raise _named_by_flag(exc, {"knots": "--knots",
                                   "friction width [rad/s]": "--friction-width [rad/s]"}
                             ) from None
    bb = make_steering(arm, "bang-bang")(start, goal)
    initial = bb if bb.success else None
    if args.init_from:
        initial = _initial_from_file(arm, args.init_from, start)
    from .collocation import collocate_named
    from .interrupts import run_interruptible
    stop = args.stop
    if stop():
        return _interrupted(args, arm, start, goal)
    # one SNOPT program of seconds to minutes: in a child process that a signal ends at once
    res = run_interruptible(collocate_named, (arm.source, start, goal),
                            {"init": "bang-bang" if args.init_from else args.init,
                             "knots": knots, "width": width, "initial": initial,
                             "obstacles": obstacles}, stop)
    if res is None:
        return _interrupted(args, arm, start, goal)
    check = res.verification_json()  # verified in the child, as rd.collocate verifies
    if stop():
        return _interrupted(args, arm, start, goal)
    bb_t = bb.duration if bb.success else None
    out = {
        "arm": arm.name, "start": start.tolist(), "goal": goal.tolist(), "init": args.init,
        "knots": knots, "friction_width": width, "status": res.solver_status,
        "success": res.success, "duration": res.duration, "bang_bang_duration": bb_t,
        "difference_pct": None if bb_t is None else 100.0 * (res.duration / bb_t - 1.0),
        "faster_than_bang_bang": None if bb_t is None else bool(res.duration < bb_t),
        "off_limit_share": res.off_limit_share, "off_limit_share_any": res.off_limit_share_any,
        "resim_goal_error": res.resim_goal_error, "resim_within_limits": res.resim_within_limits,
        "resim_final_state": res.resim_final_state.tolist(), "wall_s": res.wall_s,
        "times": res.times.tolist(), "states": res.states.tolist(), "inputs": res.inputs.tolist(),
        "obstacles": [[o.x, o.y, o.r] for o in obstacles], "init_from": args.init_from,
        "min_clearance_m": res.min_clearance_m, **check,
    }
    if args.plot:
        from .plots import plot_collocation
        _write_output(out, "plot", args.plot,
                      lambda: plot_collocation(arm, res, bb if bb.success else None, args.plot))
    if args.csv and res.segments:
        _write_csv(out, args.csv, arm, start, res.segments)
    viewer = _animation(out, args, arm, start, res.segments, obstacles)
    out.update(schema_version=SCHEMA_VERSION, versions=versions())
    if args.json:
        print(strict_json(out))
    else:
        print(f"arm {arm.name}: collocation ({knots} knots, init {args.init}, friction width "
              f"{width:g} rad/s): {res.solver_status}, {res.duration:.6f} s in {res.wall_s:.1f} s")
        if bb_t is not None:
            print(f"bang-bang optimum {bb_t:.6f} s; collocation is "
                  f"{_signed_pct(out['difference_pct'], 3)}"
                  f" ({'faster' if out['faster_than_bang_bang'] else 'not faster'})")
        print("singular-arc check: torque more than 5 % inside its limit for "
              f"{100 * res.off_limit_share[0]:.1f} % (motor 1), {100 * res.off_limit_share[-1]:.1f} % "
              f"(motor 2), {100 * res.off_limit_share_any:.1f} % (either) of the time")
        if obstacles:
            print(f"obstacles kept clear at the knots; clearance along the collocation "
                  f"trajectory (1 ms, Drake): {1e3 * res.min_clearance_m:.2f} mm")
        print(f"open-loop re-simulation on the non-smooth model (1 ms hold): goal error "
              f"{res.resim_goal_error:.3g} (scaled), within joint limits: {res.resim_within_limits}")
        if out["verified"]:
            print(f"verified: snapped to bang-bang and polished, {out['verified_duration']:.6f} s "
                  f"({_signed_pct(100 * (out['verified_duration'] / res.duration - 1), 3)} of "
                  "the collocation), re-simulated on the plant"
                  + (" and clear by Drake's geometry" if obstacles else ""))
        else:
            print(f"NOT verified: {out['verification']}")
        for key in ("plot", "csv", "html"):
            if key in out:
                print(f"{key}: {out[key]}")
    stop.clear()  # the answer is out: from here a signal ends the live view only
    _serve(viewer, stop)
    return EXIT_OK if res.success and out["verified"] and "write_errors" not in out \
        else EXIT_FAILED


def _interrupted(args, arm, start, goal) -> int:
    """A command stopped by a signal before its answer: one line (and with --json one
    strict JSON object saying so), exit 130."""
    if getattr(args, "json", False):
        print(strict_json({"arm": arm.name, "start": np.asarray(start).tolist(),
                           "goal": np.asarray(goal).tolist(), "status": "interrupted",
                           "interrupted": True, "verified": False, "duration": None}))
    print("resarm: interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


def _check_output(flag, path):
    """--plot (.png) / --csv (.csv) / --html (.html): a file that can be written, checked
    before the work."""
    if path:
        from .files import check_writable_file
        check_writable_file(path, f"--{flag}",
                            suffix={"plot": ".png", "csv": ".csv", "html": ".html"}[flag])


def _animation(out, args, arm, start, segments, obstacles=()):
    """--html / --meshcat: the Meshcat animation of ``segments`` from ``start`` (None if
    neither was asked for or there is nothing to show)."""
    if not (args.html or args.meshcat) or not segments:
        return None
    from .animation import animate
    made = {}

    def make():
        made["viewer"] = animate(arm=arm, start=start, segments=segments, obstacles=obstacles,
                                 html=args.html)
    if args.html:
        _write_output(out, "html", args.html, make)
    else:
        make()
    viewer = made.get("viewer")
    if args.meshcat and viewer is not None:
        out["meshcat_url"] = viewer.web_url()
        return viewer
    return None


def _serve(viewer, stop=None):
    """--meshcat: keep the live animation served until Ctrl-C (or ``stop()``)."""
    if viewer is None:
        return
    try:  # the announcement inside: a Ctrl-C right after it is the one that ends the view
        print(f"resarm: Meshcat at {viewer.web_url()}; Ctrl-C ends", file=sys.stderr,
              flush=True)
        while stop is None or not stop():
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass


def _write_output(out, flag, path, write):
    """Write --plot / --csv with ``write()``; a write that fails after the work (the folder
    went away) is reported in ``write_errors`` and the answer still printed."""
    try:
        write()
    except OSError as exc:
        print(f"resarm: warning: cannot write --{flag} {path} ({exc})", file=sys.stderr)
        out.setdefault("write_errors", []).append(f"--{flag} {path}: {exc}")
        return
    out[flag] = path


def _write_csv(out, path, arm, start, segments):
    from .export import write_csv
    _write_output(out, "csv", path, lambda: write_csv(path, arm, start, segments))


def _initial_from_file(arm, path, start):
    """The re-simulated segments of a saved result (``segments``: [{torque, duration}, ...])."""
    from .collocation import initial_from_segments
    from .controls import Controls
    try:
        data = json.loads(Path(path).read_text())
        if not isinstance(data, dict):
            raise TypeError("not a JSON object")
        raw = data["segments"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UsageError(f"--init-from {path}: no readable 'segments' ({exc})") from exc
    try:
        segs = Controls.from_json(raw, arm.ndof)
    except ResarmError as exc:
        raise UsageError(f"--init-from {path}: {exc}") from None
    try:
        other_start = None if "start" not in data else np.asarray(data["start"], dtype=float)
    except (TypeError, ValueError):
        raise UsageError(f"--init-from {path}: its 'start' is not a state") from None
    if other_start is not None and (other_start.shape != start.shape
                                    or not np.allclose(other_start, start)):
        raise UsageError(f"--init-from {path}: its start {data['start']} is not {start.tolist()}")
    return initial_from_segments(arm, start, segs)


#: PlannerConfig fields that ``resarm plan`` flags set (flag value None: not given).
_PLAN_FIELDS = ("steering", "iterations", "time_budget", "neighbors", "cutoff", "goal_bias",
                "velocity_weight", "seed", "informed", "estimate_margin", "path_bias", "variant",
                "connect", "metric")


#: The keys of a scene file's settings: the flags of ``resarm plan`` that it may set.
SCENE_SETTINGS = _PLAN_FIELDS + ("polish", "region")


def _scene_numbers(path, key, value, size=None):
    """A scene's list of numbers (bools and text refused: YAML reads ``true`` as a bool)."""
    ok = isinstance(value, list) and (size is None or len(value) == size) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok:
        what = "numbers" if size is None else f"{size} numbers"
        raise UsageError(f"--scene {path}: {key} must be a list of {what}, got {value!r}")
    return [float(v) for v in value]


def _load_scene(path):
    """A scene file: {arm, start, goal, obstacles: [[x, y, r], ...], preset, settings: {...}};
    every key of its type, none twice, the settings those of the flags."""
    from .arms.armfile import read_yaml_file
    try:
        data = read_yaml_file(path, "--scene")
    except ResarmError as exc:
        raise UsageError(str(exc)) from None
    if not isinstance(data, dict):
        raise UsageError(f"--scene {path}: expected a mapping of arm, start, goal, obstacles, "
                         "preset, settings")
    unknown = set(data) - {"arm", "start", "goal", "obstacles", "preset", "settings"}
    if unknown:
        raise UsageError(f"--scene {path}: unknown keys {', '.join(sorted(map(str, unknown)))}")
    for key in ("arm", "preset"):
        if key in data and not isinstance(data[key], str):
            raise UsageError(f"--scene {path}: {key} must be a name, got {data[key]!r}")
    for key in ("start", "goal"):
        if data.get(key) is not None:
            data[key] = _scene_numbers(path, key, data[key])
    obs = data.get("obstacles") or []
    if not isinstance(obs, list):
        raise UsageError(f"--scene {path}: obstacles must be a list of [x, y, r]")
    data["obstacles"] = [_scene_numbers(path, f"obstacles[{k}]", o, 3) for k, o in enumerate(obs)]
    settings = data.get("settings") or {}
    if not isinstance(settings, dict):
        raise UsageError(f"--scene {path}: settings must be a mapping")
    unknown = sorted(map(str, set(settings) - set(SCENE_SETTINGS)))
    if unknown:
        raise UsageError(f"--scene {path}: unknown settings {', '.join(unknown)} (known: "
                         f"{', '.join(SCENE_SETTINGS)}; a preset is the scene's own key)")
    if "iterations" in settings and "time_budget" in settings:
        raise UsageError(f"--scene {path}: settings give one budget, iterations or "
                         "time_budget, not both")
    for key in ("time_budget", "iterations"):
        v = settings.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))
                              or not math.isfinite(v) or v <= 0):
            raise UsageError(f"--scene {path}: settings.{key} must be a positive number, "
                             f"got {v!r}")
    return data, settings


class PlanRequest(NamedTuple):
    """What ``resarm plan``'s flags and scene file ask for (a flag over the scene's value),
    before any check against the arm (``plan_request``)."""

    arm: str  #: the arm's name
    start: list | None  #: the start state as given, None for the arm's default
    goal: list | None  #: the goal state as given, None for the arm's default
    obstacles: list  #: ``Obstacle`` s
    preset: str | None  #: the preset's name, if any
    settings: dict  #: the planner settings given (``resolve_config``'s keywords)


def plan_request(args) -> PlanRequest:
    """The ``PlanRequest`` of ``resarm plan``'s flags and scene."""
    scene, scene_settings = ({}, {}) if not args.scene else _load_scene(args.scene)
    arm = args.arm if args.arm_given else scene.get("arm", args.arm)
    start = args.start if args.start is not None else scene.get("start")
    goal = args.goal if args.goal is not None else scene.get("goal")
    obstacles = args.obstacle if args.obstacle else scene.get("obstacles") or []
    preset = args.preset or scene.get("preset")
    if preset and not args.arm_given and "arm" not in scene:
        from .planning.presets import preset_config
        arm = preset_config(preset)[0]  # a preset names its arm
    settings = dict(scene_settings)
    for key in _PLAN_FIELDS:
        v = getattr(args, key)
        if v is not None:
            settings[key] = v
            if key in ("iterations", "time_budget"):
                settings.pop("time_budget" if key == "iterations" else "iterations", None)
    if args.polish is not None:
        settings["polish"] = args.polish == "on"
    if args.region is not None:
        settings["region"] = args.region
    from .collision import Obstacle
    return PlanRequest(arm, start, goal, [Obstacle(*o) for o in obstacles], preset, settings)


def cmd_plan(args) -> int:
    from .interrupts import InterruptFlag

    # Ctrl-C and SIGTERM from here on only set a flag: the run stops at its next iteration
    # boundary, verifies, saves and prints its answer (exit 130); further interrupts while it
    # does so are absorbed the same way
    with InterruptFlag() as stop:
        return _plan(args, stop)


def _plan(args, stop) -> int:
    if args.problem:
        return _plan_problem(args, stop)
    from .arms import load_arm
    from .api import plan
    from .planning.presets import resolve_config, resumed_config
    from .planning.scenario import Scenario

    req = plan_request(args)
    start, goal, obstacles, preset, settings = (req.start, req.goal, req.obstacles,
                                                req.preset, req.settings)
    if args.resume:
        try:
            saved = Scenario.load(args.resume)
        except ResarmError as exc:
            raise UsageError(f"--resume: {exc}") from None
        extra = [k for k in settings if k not in ("iterations", "time_budget")]
        if args.out or args.overwrite:
            raise UsageError("--resume DIR writes to DIR; --out / --overwrite do not go with it")
        if (extra or obstacles or start is not None or goal is not None or preset
                or args.arm_given or args.scene):
            raise UsageError("--resume takes the run's own arm, problem and settings; only "
                             "--iterations / --time-budget may be given with it")
        arm = Scenario.load_arm(args.resume, saved.arm)
        config = resumed_config(saved.config, **settings)
    else:
        arm = load_arm(req.arm)
        if start is not None:
            start = _state(arm, start, None, "start")
        if goal is not None:
            goal = _state(arm, goal, None, "goal")
        region = settings.pop("region", None)
        if region is not None:
            try:
                r = np.asarray(region, dtype=float)
            except (TypeError, ValueError):
                raise UsageError(f"--region must be numbers, got {region!r}") from None
            if r.size != 2 * arm.nx or r.ndim > 2 or (r.ndim == 2 and r.shape[0] != 2):
                raise UsageError(f"--region needs {2 * arm.nx} values (lower and upper bound of "
                                 f"{' '.join(arm.state_names())}), got {r.size}")
            if r.ndim == 1:
                settings["region"] = (tuple(r[0::2]), tuple(r[1::2]))
            else:
                settings["region"] = (tuple(r[0]), tuple(r[1]))
        config = resolve_config(arm.name, preset, **settings)
        scenario = Scenario(arm.name, start, goal, obstacles, config)
    if args.show_settings:
        print(strict_json(config.to_json(), indent=1))
        return EXIT_OK
    if args.overwrite and not args.out:
        raise UsageError("--overwrite goes with --out DIR")
    _check_output("csv", args.csv)
    _check_output("html", args.html)
    if args.checkpoint_every is not None and not (args.out or args.resume):
        raise UsageError("--checkpoint-every goes with --out DIR or --resume DIR")
    io = {} if args.checkpoint_every is None else {"checkpoint_every": args.checkpoint_every}

    if args.resume:
        result = plan(arm, resume=args.resume, progress=True, should_stop=stop, **io,
                      budget_start=args.started,
                      **{k: getattr(config, k) for k in ("iterations", "time_budget")})
    else:
        result = plan(scenario, out_dir=args.out, progress=True, overwrite=args.overwrite,
                      should_stop=stop, budget_start=args.started, **io)
    out = result.to_json()
    ok = out.pop("ok")
    if args.csv and out.get("segments") and out.get("verified"):
        _write_csv(out, args.csv, arm, out["start"], out["segments"])
        ok = ok and "write_errors" not in out
    viewer = None
    if out.get("segments") and out.get("verified"):
        viewer = _animation(out, args, arm, out["start"], out["segments"],
                            [tuple(o) for o in out.get("obstacles") or []])
        ok = ok and "write_errors" not in out
    if not args.all_classes:
        classes = out.get("classes", [])
        out["classes"] = [{k: c[k] for k in ("class", "duration", "source", "polished_paths",
                                         "seeds") if k in c} for c in classes]
    if args.json:
        print(strict_json(out))
    else:
        _print_plan(out, args.all_classes)
    if not out["interrupted"]:
        stop.clear()  # from here Ctrl-C ends the live view, not the run
        _serve(viewer, stop)
    if out["interrupted"]:
        return EXIT_INTERRUPTED
    return EXIT_OK if ok else EXIT_FAILED


#: The flags of ``resarm plan`` that a Dynobench problem takes (its file is the rest), and
#: what ``main`` sets beside them (the interrupt flag, the command's start).
_PROBLEM_FLAGS = ("problem", "time_budget", "seed", "json", "out", "stop", "started", "func",
                  "command")


def _plan_problem(args, stop) -> int:
    """``resarm plan --problem FILE.yaml``: a Dynobench problem on its own Euler model."""
    given = ["arm"] if args.arm_given else []
    given += [k for k, v in vars(args).items() if k not in _PROBLEM_FLAGS
              and k not in ("arm", "arm_given") and v not in (None, False, [], ())]
    if given:
        raise UsageError(f"--problem takes --time-budget, --seed, --json and --out only "
                         f"(got --{given[0].replace('_', '-')})")
    budget = 60.0 if args.time_budget is None else args.time_budget
    if not budget > 0:
        raise UsageError(f"--time-budget must be > 0, got {budget:g}")
    from .api import start_problem
    out_dir = Path(args.out) if args.out else None
    db, problem, worker = start_problem(
        args.problem, prepare=None if out_dir is None
        else lambda: out_dir.mkdir(parents=True, exist_ok=True))

    def progress(steps, feasible, elapsed):
        sys.stderr.write(f"[resarm plan] {elapsed:.1f} s  {steps} steps ({steps * db.DT:.2f} s): "
                         f"{'a solution' if feasible else 'none'}\n")
    sol = db.solve(problem, budget, seed=args.seed or 0, should_stop=stop, progress=progress,
                   worker=worker)
    out = sol.to_json()
    # Ctrl-C or SIGTERM: the best solution so far is printed and saved, and the exit is 130
    out["interrupted"] = interrupted = bool(stop())
    if interrupted and sol.actions is None:
        out["status"] = "interrupted"
    if out_dir is not None and sol.actions is not None:
        out["solution"] = str(db.write_solution(sol, out_dir / "solution.yaml"))
    if out_dir is not None:
        (out_dir / "result.json").write_text(strict_json(out) + "\n")
    out.update(schema_version=SCHEMA_VERSION, versions=versions())
    if args.json:
        print(strict_json(out))
    elif sol.actions is None:
        print(f"{problem.name}: no solution within {budget:g} s "
              f"({len(sol.tried)} transcriptions tried)")
    else:
        print(f"{problem.name}: {sol.cost:.2f} s ({len(sol.actions)} steps of {db.DT} s), "
              f"first solution after {sol.first_s:.1f} s; open loop {sol.check.goal_distance:.2e} "
              f"from the goal (Dynobench's distance; its checker's bound {db.GOAL_TOL:g}), "
              f"peak speed {sol.check.max_speed:.3f} rad/s")
    if interrupted:
        print("resarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if sol.status == "success" else EXIT_FAILED


def _signed_pct(pct, decimals=2):
    """A signed percentage as printed: ``decimals`` decimals, or two more where those would
    round it to zero, so that a small gap never prints as "-0.00 %"."""
    if pct == 0.0:
        return f"{0.0:+.{decimals}f} %"
    if abs(pct) < 0.5 * 10.0 ** -decimals:
        decimals += 2
    return f"{pct:+.{decimals}f} %"


def _gap_pct(duration, optimum):
    """The gap of ``duration`` over ``optimum`` as printed (``_signed_pct``): a path a
    few microseconds from the optimum may lie on either side of it, the optimum being itself
    an answer within the steering's tolerance."""
    return _signed_pct(100.0 * (duration / optimum - 1.0))


def _print_plan(out, all_classes):
    if out["status"] == "infeasible":
        c = out["certificate"]
        print(f"arm {out['arm']}: infeasible, {out['reason']} ({c['grid'][0]} x {c['grid'][1]} "
              f"cells within {1e3 * c['bound_m']:.2f} mm; the certificate is in the JSON)")
        if out.get("out"):
            print(f"results in {out['out']}")
        return
    d = out["duration"]
    p = out["planned"]
    pd = p.get("duration")
    print(f"arm {out['arm']}, steering {out['steering']}, settings {out['settings']['preset']}: "
          f"{out['status']}, best {'-' if d is None else f'{d:.6f} s'}"
          f"{' (verified)' if out.get('verified') else ''}"
          f"{'' if not out.get('class') else ', ' + out['class']}")
    print(f"  tree: {'-' if pd is None else f'{pd:.6f} s'} after {out['iterations']} iterations, "
          f"{out['vertices']} vertices, {out['planner_wall_s']:.1f} s"
          f"{'' if pd is None else (', verified' if p.get('verified') else ', NOT verified')}")
    if "polished" in out:
        q = out["polished"]
        print(f"  polished: {q['duration']:.6f} s ({q['class']}, from {q['source']})")
    if out.get("optimum"):
        print(f"  unobstructed optimum {out['optimum']:.6f} s"
              + (f"; best is {_gap_pct(d, out['optimum'])}" if d else ""))
    if all_classes:
        for c in out.get("classes", []):
            counts = (f"; {c['polished_paths']} polished path(s), {c['seeds']} from seeds"
                      if "seeds" in c else "")
            print(f"    class {c['class']}: {c['duration']:.6f} s ({c['source']}{counts})")
    if out.get("min_clearance_m") is not None:
        certified = out.get("certified_clearance_m")
        between = "" if certified is None else f", at least {1e3 * certified:.2f} mm between them"
        print(f"  clearance {1e3 * out['min_clearance_m']:.2f} mm at the re-simulation's samples"
              f"{between}")
    if out.get("out"):
        print(f"results in {out['out']}")


def _print_summary(out, result):
    print(f"arm {out['arm']}, steering {out['steering']}: {out['start']} -> {out['goal']}")
    print(f"status: {out['status']}")
    if out["duration"] is None:
        if "certificate" in out:
            print(f"  proof: {out['certificate']['reason']}")
        elif out["status"] == "no_solution":
            print("  no motion found, and none proved impossible; what was tried:")
        for c in result.info.get("candidates", []):
            limits = ("" if c.get("within_limits", True) else
                      " (exceeds the velocity limits)" if c.get("within_velocity_limits") is False
                      else " (leaves the joint limits)" if c.get("reached", True)
                      else " (does not reach the goal)")
            print(f"  candidate {c.get('sequence')}: {c.get('solver_status', '')}{limits}")
        return
    print(f"duration: {out['duration']:.6f} s   (wall {out['wall_s'] * 1e3:.2f} ms)")
    if "motion" in out:
        refined, held = out.get("refined_structure"), out.get("held_at_top_speeds")
        how = (f"{len(out['segments'])} arcs, faster than the steering's three-switch "
               f"{refined['steering_duration']:.6f} s" if refined else
               f"{len(out['segments'])} segments held at the top speeds, the unlimited "
               f"optimum {held['unlimited_duration']:.6f} s" if held else
               f"initial torque signs {out['signs']}, switch sequence {out['switches']}")
        print(f"motion: {out['motion']}  ({how}; peak speeds {out['peak_speeds'][0]:.2f}, "
              f"{out['peak_speeds'][1]:.2f} rad/s)")
    for i, seg in enumerate(out["segments"]):
        tq = ", ".join(f"{v:+.4f}" for v in seg["torque"])
        print(f"  segment {i + 1}: torque [{tq}] Nm for {seg['duration']:.6f} s")
    for t, x in zip(out["switch_times"], out["switch_states"]):
        print(f"  switch at t = {t:.6f} s, state [{', '.join(f'{v:.5f}' for v in x)}]")
    print(f"goal error (scaled, eq. 4.28): {out['goal_error']:.2e}  (tolerance {out['goal_tolerance']:.0e})")
    nc = out.get("necessary_conditions")
    if nc and nc.get("checked"):
        print(f"Pontryagin's conditions: {'hold' if nc['holds'] else 'do NOT all hold'} "
              f"(one costate fits the switches to {nc['costate_residual']:.1e}; the switching "
              f"function opposes the torque on {sum(a['holds'] for a in nc['arcs'])} of "
              f"{len(nc['arcs'])} arcs)")
    elif nc:
        print(f"Pontryagin's conditions: not checked ({nc['reason']})")
    if "model_error" in out:
        print(f"approximation error on the real dynamics: {out['model_error']:.4f} (scaled)")
    rv = out["resim_goal_error"]
    if "model_error" in out:
        print(f"independent re-simulation on the real dynamics: goal error {rv:.2e} "
              "(approximate steering: its trajectory is one of the approximate model)")
    else:
        print(f"independent re-simulation: goal error {rv:.2e} -> "
              f"{'verified' if out['verified'] else 'NOT verified'}")
    for o in out.get("local_optima", []):
        print(f"  local optimum: {o['duration']:.6f} s, {o['motion']}, {o['signs']} {o['switches']}"
              f"{', verified' if o['verified'] else ', NOT verified'}")
    if "plot" in out:
        print(f"plot: {out['plot']}")


@contextlib.contextmanager
def _solver_output_to_stderr():
    """SNOPT writes some messages straight to file descriptor 1: point it at stderr, so that
    stdout carries only the answer (one JSON object with --json); Python's own stdout keeps
    writing to the real stdout."""
    try:
        sys.stdout.flush()
    except OSError:  # a reader gone away: the guard of main() reports what follows
        pass
    try:
        uses_fd1 = sys.stdout.fileno() == 1
    except (AttributeError, OSError, ValueError):
        uses_fd1 = False
    try:
        saved = os.dup(1)
    except OSError:  # no stdout at all
        yield
        return
    os.dup2(2, 1)
    old = sys.stdout
    if uses_fd1:
        sys.stdout = open(saved, "w", closefd=False, encoding=old.encoding or "utf-8")
    try:
        yield
    finally:
        try:
            sys.stdout.flush()
        except OSError:  # main()'s guard has reported it
            pass
        finally:
            if uses_fd1:
                sys.stdout = old
            os.dup2(saved, 1)
            os.close(saved)


class _GuardedStdout:
    """stdout that records, instead of raising, the first error of a write (a full disk, a
    reader gone away): the command goes on and saves its files, and ``main`` reports
    the error in one line at the end."""

    def __init__(self, stream, problem: str | None = None):
        self.stream, self.problem, self.broken_pipe = stream, problem, False

    def _failed(self, exc: OSError):
        self.broken_pipe = isinstance(exc, BrokenPipeError)
        self.problem = exc.strerror or str(exc)
        # the stream's buffer still holds what failed: its descriptor is pointed at
        # /dev/null, so that the flushes still to come (at exit too) succeed
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, self.stream.fileno())
            os.close(null)
            self.stream.flush()
        except (OSError, ValueError, AttributeError):
            pass

    def write(self, text):
        if self.problem is None:
            try:
                return self.stream.write(text)
            except OSError as exc:
                self._failed(exc)
        return len(text)

    def flush(self):
        if self.problem is None:
            try:
                self.stream.flush()
            except OSError as exc:
                self._failed(exc)

    def __getattr__(self, name):  # fileno, isatty, encoding: the stream's own
        return getattr(self.stream, name)


def _stdout_or_placeholder() -> str | None:
    """Why stdout cannot take the answer (closed: ``>&-``), None when it can.  A closed file
    descriptor 1 is taken by /dev/null at once, so that no file the command opens later
    (a result, a checkpoint) becomes descriptor 1, where SNOPT writes."""
    try:
        os.fstat(1)
        closed = sys.stdout is None
    except OSError:
        fd = os.open(os.devnull, os.O_WRONLY)
        if fd != 1:
            os.dup2(fd, 1)
            os.close(fd)
        closed = True
    if closed:
        sys.stdout = open(1, "w", closefd=False, encoding="utf-8")
        return "stdout is closed"
    return None


def main(argv=None) -> int:
    """Run one command; exit codes: 0 done, 1 no verified answer, 2 bad input (one line on
    stderr), 130 interrupted (``plan`` prints and saves its best path first).  An answer
    that cannot be written to stdout (closed, a full disk) is one line on stderr and exit 1;
    the files of ``--out`` are written all the same."""
    called = time.perf_counter()
    parser = _build_parser()
    args = parser.parse_args(argv)
    from . import _early_signals
    # when the command started: its entry point's first act, else this call; the imports and
    # the kernels' loading are part of what its user waits for (``plan``'s budget counts them)
    args.started = called if _early_signals.started is None else _early_signals.started
    from .interrupts import InterruptFlag
    closed = _stdout_or_placeholder()
    flag = InterruptFlag()
    args.stop = flag
    guard = None
    try:
        with flag, _solver_output_to_stderr():
            guard = sys.stdout = _GuardedStdout(sys.stdout, closed)
            try:
                if _early_signals.seen:  # a signal while the command was importing
                    if getattr(args, "json", False):
                        print(strict_json({"status": "interrupted", "interrupted": True,
                                           "verified": False, "duration": None}))
                    print("resarm: interrupted", file=sys.stderr)
                    code = EXIT_INTERRUPTED
                else:
                    code = args.func(args)
                guard.flush()
            finally:
                sys.stdout = guard.stream
    except ResarmError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the message holds
        print(f"resarm: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("resarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if guard is not None and guard.problem is not None:
        if not guard.broken_pipe:  # a reader that went away (`| head`) is not an error
            print(f"resarm: error: cannot write the answer to stdout ({guard.problem})"
                  + ("; the run folder holds it" if getattr(args, "out", None) else ""),
                  file=sys.stderr)
        try:
            sys.stdout = open(os.devnull, "w")  # nothing more goes there at exit
        except OSError:
            pass
        return EXIT_FAILED
    return code


def command() -> None:
    """The ``resarm`` command: ``main``, then its exit code, whatever signal comes once
    the answer is out."""
    from .interrupts import ignore_signals_from_now
    code = main()
    ignore_signals_from_now()
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover  (python -m resarm_drake.cli: the signals
    command()                 # recorded since this module's first line, Drake loaded here)
