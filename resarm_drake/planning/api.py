"""``plan()``: one planning run from Python, with the same defaults as ``resarm plan``.

A run is: the problem (arm, start, goal, obstacles), a
:class:`~resarm_drake.planning.presets.PlannerConfig` (the per-arm defaults,
a thesis preset, or either with changes), then

1. with polish on, the seeds: the steering's direct start -> goal answer
   (verified, it is the optimum when nothing is in the way, and then also
   with the obstacles, which add no faster path); otherwise, around the
   obstacles, every unobstructed local optimum (push and pull) and a
   collocation from a straight line (in a second process while the planner
   runs, ended with the run) snapped to bang-bang, each polished around the
   obstacles (:mod:`resarm_drake.polish`);
2. RRT* for the budget left, its path-biased samples drawn near the best
   tree path and near the best polished one; whenever the tree's best path
   improves it is polished (anytime, at most a quarter of the wall time);
3. at the end the best tree path of each homotopy class (push / pull, side
   of each obstacle) is polished;
4. the reported path is the best *verified* one: re-simulated on the plant
   (DOP853, 1 ms steps with obstacles) and checked with Drake's geometry.

The result is a JSON-ready dict: ``duration`` / ``segments`` of the best
verified path, ``planned`` (the tree's own best), ``polished`` (the best
polished path, with its class and source), ``classes`` (best per class,
fastest first), ``collocation`` (where it ran), ``settings`` (the resolved
configuration) and the run's counters.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import ParameterError, require_number
from ..controls import Controls
from ..files import SCHEMA_VERSION, versions
from .presets import PlannerConfig, default_config, preset_config
from .result import PlanResult

RESULT_FILE = "result.json"
#: Seconds between tree checkpoints (the first comes with the first solution).
CHECKPOINT_EVERY = 30.0
MAX_CHECKPOINT_EVERY = 24 * 3600.0


def resolve_config(arm_name: str, preset: str | None = None, base: PlannerConfig | None = None,
                   **changes) -> PlannerConfig:
    """The configuration of a run: ``base`` or the preset or the arm's defaults, with changes."""
    if base is None:
        if preset is not None:
            preset_arm, base = preset_config(preset)
            if preset_arm != arm_name:
                raise ParameterError(f"preset {preset!r} is for arm {preset_arm}, not {arm_name}")
        else:
            base = default_config(arm_name)
    known = {f.name for f in dataclasses.fields(PlannerConfig)}
    unknown = sorted(set(changes) - known)
    if unknown:
        raise ParameterError(f"unknown planner settings: {', '.join(unknown)}")
    changes = {k: v for k, v in changes.items() if v is not None}  # None: not given
    if changes.get("cutoff") == math.inf:
        changes["cutoff"] = None  # an infinite cutoff is none
    # one budget given: it replaces the other
    if "iterations" in changes:
        changes.setdefault("time_budget", None)
    if "time_budget" in changes:
        changes.setdefault("iterations", None)
    if not changes:
        return base
    custom = base.replace(**changes)
    changed = sorted(k for k in changes if getattr(custom, k) != getattr(base, k))
    if not changed:
        return base
    return custom.replace(preset=f"{base.preset} (changed: {', '.join(changed)})")


def resumed_config(config: PlannerConfig, iterations=None, time_budget=None,
                   **others) -> PlannerConfig:
    """The configuration of a resumed run (its saved one), with a new budget if given.

    A resumed run keeps its problem and settings; only the budget may change.
    """
    if others:
        raise ParameterError("a resumed run takes its own settings; only iterations / "
                             f"time_budget may be given, not {', '.join(sorted(others))}")
    if iterations is None and time_budget is None:
        return config
    return config.replace(iterations=iterations, time_budget=time_budget)


def plan(arm, start=None, goal=None, obstacles=(), config: PlannerConfig | None = None, *,
         preset: str | None = None, out_dir=None, resume=None, overwrite: bool = False,
         checkpoint_every: float = CHECKPOINT_EVERY, progress: bool = False,
         all_classes: bool = True, should_stop=None, budget_from: float | None = None,
         **settings) -> PlanResult:
    """Plan the fastest verified motion from ``start`` to ``goal``; see the module docstring.

    ``arm``: a name (``"linear1"``, ``"ra1"``, ``"ra2"``), an ArmModel, or a
    :class:`~resarm_drake.planning.scenario.Scenario` (the whole problem and
    configuration; then only keyword settings may change it).
    ``config`` / ``preset`` / ``settings``: the configuration (default: the
    arm's measured defaults); keyword settings are PlannerConfig fields.
    ``out_dir``: write ``settings.json`` (the scenario), ``result.json``, the tree
    checkpoint (``checkpoint.npz``: after the first solution, every
    ``checkpoint_every`` seconds and at the end) and the figures there, each
    file replaced atomically; a folder that holds an earlier run is refused
    unless ``overwrite``.  ``resume``: a folder of an earlier run whose tree
    grows on (its scenario is used; a run killed before its first checkpoint
    starts its tree afresh).
    ``budget_from``: the ``time.perf_counter()`` time the time budget counts from (default:
    the call; the command line passes its process's start).
    ``should_stop``: a callable asked between iterations and polish steps (True
    ends the run, which then verifies and reports as usual); by default Ctrl-C
    and SIGTERM set such a flag for the run's duration (:class:`InterruptFlag`).
    Returns a :class:`~resarm_drake.planning.result.PlanResult` (the JSON answer of
    ``resarm plan --json`` as a dict, with typed properties: ``status``, ``success``,
    ``segments``, ``trajectories()``, ``animate()``); raises a ResarmError on bad input,
    before any work.
    """
    from ..arms import ArmModel, load_arm
    from ..steering import planner_steering
    from .scenario import SETTINGS_FILE, Scenario

    require_number("checkpoint period [s]", checkpoint_every, 0.0, MAX_CHECKPOINT_EVERY,
                   lo_open=True)
    model = arm if isinstance(arm, ArmModel) else None
    resumed = resume is not None
    if resumed:
        saved = Scenario.load(resume)
        scenario = saved.replace(config=resumed_config(saved.config, **settings))
        out_dir = out_dir or resume
    elif isinstance(arm, Scenario):
        if start is not None or goal is not None or obstacles or config is not None or preset:
            raise ParameterError("a Scenario holds its problem and configuration: give "
                                 "keyword settings only")
        scenario = arm
        if settings:
            scenario = scenario.replace(config=resolve_config(
                scenario.arm, base=scenario.config, **settings))
    else:
        name = arm.name if model is not None else arm
        if not isinstance(name, str):
            raise ParameterError(f"arm must be a name, an ArmModel or a Scenario, got {arm!r}")
        if config is None:
            config = resolve_config(name, preset, **settings)
        elif settings:
            config = resolve_config(name, base=config, **settings)
        scenario = Scenario(name, start, goal, obstacles, config)
    if model is None or model.name != scenario.arm:
        model = load_arm(scenario.arm)
    scenario = scenario.resolved(model)
    steer = planner_steering(model, scenario.config.steering)  # no fallbacks (PLANNER_OPTIONS)
    lock = None
    if out_dir is not None:
        from ..files import RunFolderLock, check_writable_folder
        out_dir = check_writable_folder(out_dir, "--out")
        lock = RunFolderLock(out_dir).acquire()  # held for the run's life
        try:
            _prepare_folder(out_dir, resumed, overwrite)
        except BaseException:
            lock.release()
            raise
    checkpoint = None  # a resumed run's checked checkpoint (None: none was written yet)
    if resumed:
        from .checkpoint import check_checkpoint
        checkpoint = check_checkpoint(resume, scenario.problem_json(), saved.config.to_json())
    if progress:
        sys.stderr.write(f"[resarm plan] arm {model.name}, settings {scenario.config.preset}: "
                         "starting (Ctrl-C stops the run and keeps its best path)\n")
        sys.stderr.flush()

    owner = saved.config.to_json() if resumed else None  # what the run's checkpoints belong to
    args = (model, steer, scenario, owner, checkpoint, resume if resumed else None, out_dir,
            progress, all_classes, checkpoint_every, budget_from)
    _warm_up(model, steer)  # outside the budget: a fresh install compiles its kernels here
    try:
        if should_stop is not None:
            return PlanResult(_run(*args, should_stop))
        with InterruptFlag() as stop:
            return PlanResult(_run(*args, stop))
    finally:
        if lock is not None:
            lock.release()


def _warm_up(arm, steer):
    """Load (on a fresh install: compile, about a minute) the compiled kernels a run uses,
    so that a time budget is spent on planning: the steering, and on the two-dof arm the
    polish's sensitivities and clearance envelopes, and the compiled collocation of the
    seeds (whose process loads it from the cache written here)."""
    from ..fast_collocation import warm_up as warm_up_collocation
    warm_up_collocation(arm)
    res = steer(arm.default_start, arm.default_goal)
    if arm.ndof == 2 and res.success:
        from ..collision import FastCollisionChecker
        from ..polish import polish
        far = [(50.0, 50.0, 0.1)]  # no obstacle near the arm: only the kernels run
        FastCollisionChecker(arm, far).clearance(arm.default_start[None, :2])
        polish(arm, arm.default_start, arm.default_goal, res.segments, far, rounds=1,
               max_iterations=1, fast=steer.fast)


#: The files of a run folder (the figures' names come from the plots).
RUN_FILES = ("settings.json", "result.json", "checkpoint.npz", "tree.png", "cspace.png",
             "motion.png", "workspace.png", "cost_history.png")


def _prepare_folder(out_dir, resumed, overwrite):
    """Refuse a folder that holds an earlier run (unless ``overwrite``) or files a run did not
    write; with ``overwrite``, remove the earlier run's files."""
    from ..files import foreign_entries
    from .checkpoint import CHECKPOINT_FILE
    from .scenario import SETTINGS_FILE
    if resumed:
        return
    if (out_dir / SETTINGS_FILE).exists():
        if not overwrite:
            raise ParameterError(f"{out_dir} holds an earlier run: resume it, or overwrite "
                                 "it, or choose another folder")
        for f in (CHECKPOINT_FILE, RESULT_FILE, SETTINGS_FILE):
            (out_dir / f).unlink(missing_ok=True)
        return
    foreign = foreign_entries(out_dir, RUN_FILES)
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise ParameterError(f"{out_dir} is not empty and holds no run ({shown}): choose an "
                             "empty or new folder")


from ..interrupts import InterruptFlag  # noqa: E402  (re-exported: one mechanism)


def _run(arm, steer, scenario, owner, checkpoint, resume, out_dir, progress, all_classes,
         checkpoint_every, budget_from, stop):
    """The body of :func:`plan` on a resolved scenario (see the module docstring).

    ``owner``: a resumed run's saved configuration (JSON), which its checkpoints keep
    belonging to; ``checkpoint``: its checked checkpoint (None: the tree starts afresh).
    """
    from ..files import atomic_write_text, strict_json
    from ..steering import make_steering
    from .checkpoint import restore_tree, save_tree
    from .runner import build_planner, verify_plan

    t_run = time.perf_counter()
    approximate = steer.name == "approx-analytic"  # its edges live in the approximate model
    if approximate and scenario.config.polish:
        scenario = scenario.with_settings(polish=False)
    config = scenario.config
    start, goal, obstacles = scenario.start_array, scenario.goal_array, list(scenario.obstacles)
    from .runner import region_of
    region = region_of(arm, config)
    problem = scenario.problem_json()
    out_dir = Path(out_dir) if out_dir else None
    saved_config = owner if owner is not None else config.to_json()
    if out_dir is not None and resume is None:
        scenario.save(out_dir, {"versions": versions()})

    def say(msg):
        if progress:
            sys.stderr.write(f"{chr(13) if sys.stderr.isatty() else ''}[resarm plan] {msg}\n")
            sys.stderr.flush()

    # the last verification and the answer's writing come after the deadline: they get
    # END_RESERVE_S of it
    deadline = Deadline(t_run if budget_from is None else min(budget_from, t_run),
                        None if config.iterations is not None or config.time_budget is None
                        else max(0.5 * config.time_budget, config.time_budget - END_RESERVE_S))
    cspace, certificate, routes = None, None, []
    if arm.ndof == 2 and obstacles:
        from .cspace import map_and_certificate
        cspace, certificate = map_and_certificate(arm, obstacles, start, goal,
                                                  deadline=deadline.end)
        if certificate is not None:
            say(f"no motion exists: {certificate['reason']} ({cspace.shape[0]} x "
                f"{cspace.shape[1]} cells, bound {1e3 * cspace.bound:.2f} mm)")
            return _infeasible(arm, steer, scenario, cspace, certificate, out_dir, t_run)
        if config.polish:
            routes = cspace.routes(start, goal)
            say(f"configuration-space map: {cspace.shape[0]} x {cspace.shape[1]} cells, "
                f"{len(routes)} route(s) around the obstacles")

    background = None
    if config.polish and cspace is not None and not stop():
        # started before the direct answer is known (its process takes seconds to start);
        # ended at once when that answer clears the obstacles
        from .polishing import BackgroundCollocation
        jobs = [{"route": r.q, "label": f"route {k + 1}: {', '.join(r.sides) or 'direct'}"}
                for k, r in enumerate(routes)] + [{"label": "linear start"}]
        background = BackgroundCollocation(arm, start, goal, obstacles, jobs)
    optimum = steer(start, goal)
    polisher = None
    seeds = []  # the collocation seeds' entries, in the order they came
    planner = None

    def take_seeds(entries):
        for entry in entries:
            seeds.append(entry)
            if not stop() and not deadline.passed():
                polisher.seed_snapped(entry)
        if entries and planner is not None:
            guide()

    def poll_seeds():
        if background is not None and not background.done and not stop():
            take_seeds(background.poll())

    if config.polish:
        from .polishing import Polisher
        polisher = Polisher(arm, start, goal, obstacles, fast=steer.fast, h_max=steer.h_max,
                            t0=t_run, should_stop=lambda: stop() or deadline.passed(),
                            time_left=deadline.left, deadline=deadline.end)
        direct_ok = False
        if optimum.success:
            from ..steering.verify import check_segments
            chk = check_segments(arm, start, goal, optimum.segments, steer.goal_tolerance + 1e-6,
                                 obstacles=obstacles).without_simulation()
            direct_ok = chk.verified
            if direct_ok:
                polisher.add_verified(optimum.segments, "direct steering", chk)
        # when the unobstructed optimum clears the obstacles, no path around them is faster:
        # the obstacle seeds are skipped
        if background is not None and (direct_ok or stop()):
            background.close()
            background = None
        if background is not None:
            say(f"collocation along {len(routes)} route(s) and from a straight line around the "
                "obstacles (second process) ...")
            if deadline.left() >= FREE_OPTIMA_MIN_S:
                say("polishing the unobstructed local optima around the obstacles ...")
                polisher.seed_free_optima(lambda **kw: make_steering(arm, config.steering, **kw),
                                          between=poll_seeds)
            poll_seeds()
        b = polisher.best()
        if b is not None:
            say(f"seeds: best {b['duration']:.6f} s ({b['class']}, {b['source']})")
    seed_wall = time.perf_counter() - t_run

    rrt = config.rrt_settings()
    if rrt.time_budget is not None:
        # the seeds' time counts against the run's budget, and the final polish of the
        # classes keeps its share of it (the planner gets at least a second)
        reserve = FINAL_POLISH_SHARE * rrt.time_budget if polisher is not None else 0.0
        rrt = dataclasses.replace(rrt, time_budget=max(
            min(1.0, rrt.time_budget), deadline.left() - reserve))
    planner = build_planner(arm, steer, start, goal, rrt, region, config.velocity_weight,
                            config.metric, obstacles, cspace=cspace)
    if resume is not None:
        if checkpoint is not None:
            restore_tree(planner, checkpoint)
        else:
            say(f"{resume} has no checkpoint yet (the run ended before its first one): "
                "the tree starts afresh")

    route_states = _route_states(routes, start, goal)

    def guide():
        b = polisher.best() if polisher else None
        if b is not None:
            planner.guides = np.asarray(polisher.trajectory(b["segments"])[1])
        elif route_states is not None:
            planner.guides = route_states  # until a path is polished: near the routes

    guide()
    state = {"polished_cost": None}


    def on_progress(p):
        poll_seeds()
        _, c = p.best_goal()
        if polisher is not None and c is not None and c != state["polished_cost"] and not stop():
            elapsed = time.perf_counter() - t_run
            if polisher.wall_s <= 0.25 * elapsed:
                state["polished_cost"] = c
                polisher.polish_path(p.result().segments, "tree (anytime)")
                guide()
        if progress:
            best = "-" if c is None else f"{c:.5f} s"
            b = polisher.best() if polisher else None
            pol = "" if b is None else f"  polished {b['duration']:.5f} s"
            msg = (f"iteration {p.iteration}  vertices {p.n}  tree {best}{pol}  steer "
                   f"{p.counters['steer_successes']}/{p.counters['steer_calls']}")
            _progress_line(p, msg, state)

    write_errors = []

    def checkpoint(p):
        if out_dir is not None and not write_errors:
            try:
                save_tree(p, out_dir, problem, saved_config)
            except OSError as exc:  # the run goes on; the answer is still printed and returned
                write_errors.append(f"checkpoint: {exc}")
                say(f"warning: cannot write the checkpoint ({exc}); the run goes on")

    try:
        planner.run(progress=on_progress, checkpoint=checkpoint,
                    should_stop=lambda: stop() or deadline.passed(),
                    checkpoint_every=checkpoint_every)
    finally:
        if background is not None:
            take_seeds(background.poll())  # done at the very end?
            seeds.extend(background.close())
    interrupted = stop()
    if interrupted:
        say("interrupted: verifying and saving the best path so far")
    if progress:
        sys.stderr.write("\n")

    # the tree's own best, verified independently
    check = verify_plan(arm, planner, obstacles)
    tree = planner.result()
    if polisher is not None and not interrupted:
        from .polishing import MAX_CLASSES
        # the best tree path of each class, polished
        seen = {}
        for cost, segs in planner.goal_paths():
            label = polisher.classify(segs)
            if label not in seen:
                seen[label] = (cost, segs)
        for label, (cost, segs) in sorted(seen.items(), key=lambda kv: kv[1][0])[:MAX_CLASSES]:
            if deadline.passed():
                break
            polisher.polish_path(segs, f"tree, best of class {label}")
        polisher.refine(MAX_CLASSES)
    if polisher is not None and tree.segments and check is not None and check.verified:
        polisher.add_verified(tree.segments, "tree", check.without_simulation())

    out = dict(problem)
    out.update({
        "steering": steer.name, "settings": config.to_json(),
        "iterations": tree.iterations, "vertices": tree.vertices,
        "history": tree.history, "wall_s": time.perf_counter() - t_run,
        "planner_wall_s": tree.wall_s, "seed_wall_s": seed_wall,
        "goal_tolerance": planner.settings.goal_tolerance,
        "optimum": optimum.duration if optimum.success else None,
        "interrupted": interrupted,
    })
    for k in ("steer_calls", "steer_successes", "rewire_attempts", "rewire_successes",
              "goal_attempts", "goal_successes"):
        out[k] = tree.counters.get(k, 0)
    planned = {"status": tree.status, "duration": tree.duration,
               "segments": Controls.json_of(tree.segments),
               "final_state": tree.path[-1].tolist() if tree.segments else None}
    if check is not None:
        planned.update(check.to_json())
    if check is not None and check.simulation is not None:
        planned["resim_final_state"] = check.final_state.tolist()
        if arm.ndof == 2:
            from .polishing import path_class
            sim = check.simulation
            planned["class"] = path_class(arm, sim.times, sim.states, obstacles)
    out["planned"] = planned
    best = polisher.best() if polisher else None
    if best is not None:
        out["polished"] = {"duration": best["duration"], "class": best["class"],
                           "source": best["source"], "segments": Controls.json_of(best["segments"]),
                           **best["check"].to_json()}
        if all_classes:
            out["classes"] = [{"class": e["class"], "duration": e["duration"],
                               "source": e["source"], "segments": Controls.json_of(e["segments"]),
                               **e["check"].to_json()} for e in polisher.ranked()]
        out["polish_log"] = polisher.log
        out["timeline"] = polisher.timeline
        out["polish_wall_s"] = polisher.wall_s
    linear = [e for e in seeds if e.get("label") == "linear start"]
    if linear:
        out["collocation"] = {k: v for k, v in linear[0].items() if k != "segments"}
    if routes:
        out["route_seeds"] = [{k: v for k, v in e.items() if k != "segments"} for e in seeds
                              if e.get("label") != "linear start"]
    if cspace is not None:
        out["cspace"] = _map_json(cspace, routes)
    out["budget_cut"] = deadline.cut
    # the reported path: the best verified one
    if best is not None:
        out.update(status="success", duration=best["duration"],
                   segments=Controls.json_of(best["segments"]), verified=True,
                   source=best["source"], **{k: v for k, v in best["check"].to_json().items()
                                            if k != "verified"})
        if arm.ndof == 2:
            out["motion"] = best["class"].split()[0]
            out["class"] = best["class"]
    else:
        out.update(status=tree.status, duration=tree.duration, segments=planned["segments"],
                   verified=bool(check is not None and check.verified), source="tree")
        if check is not None:
            out.update({k: v for k, v in check.to_json().items() if k != "verified"})
            if arm.ndof == 2:
                out["motion"] = planned["class"].split()[0]
    out["approximate"] = approximate
    out["schema_version"] = SCHEMA_VERSION
    out["versions"] = versions()
    if out_dir is not None:
        out["out"] = str(out_dir)
        try:
            atomic_write_text(out_dir / RESULT_FILE, strict_json(out, indent=1))
            out["figures"] = _figures(arm, steer, planner, optimum, check, out_dir, obstacles,
                                      best, cspace, routes)
            atomic_write_text(out_dir / RESULT_FILE, strict_json(out, indent=1))
        except OSError as exc:  # e.g. the folder went away: the answer is still returned
            write_errors.append(f"{out_dir}: {exc}")
            say(f"warning: cannot write to {out_dir} ({exc}); the answer is printed only")
    if write_errors:
        out["write_errors"] = write_errors
    out["ok"] = out["status"] == "success" and (bool(out.get("verified")) or approximate) \
        and not write_errors
    return out


def _figures(arm, steer, planner, optimum, check, out_dir, obstacles, best, cspace=None,
             routes=()):
    if arm.ndof == 1:
        from ..plots import plot_plan_1dof
        return plot_plan_1dof(arm, steer, planner, optimum, check, out_dir)
    from ..arms.simulate import resimulate
    from ..plots import plot_plan_2dof
    reported = None
    if best is not None and best["source"] != "tree":
        sim = resimulate(arm, planner.start, best["segments"], max_step=1e-3)
        reported = (f"reported ({best['class']})", sim, best["segments"], best["duration"])
    return plot_plan_2dof(arm, planner, optimum, check, out_dir, obstacles, reported, cspace,
                          routes)


#: Share of a time budget kept for the final polish of the classes.
FINAL_POLISH_SHARE = 0.1
#: Seconds of a time budget kept for what follows the deadline: the independent
#: re-simulation of the answer, and writing it.
END_RESERVE_S = 1.0
#: Seconds of budget the seeds from the unobstructed local optima need to start: their
#: multistart steering alone takes about a second, each polish of them one or more.
FREE_OPTIMA_MIN_S = 5.0


class Deadline:
    """The end of a run's time budget (none: no deadline), and what it cut short."""

    def __init__(self, t0: float, budget: float | None):
        self.end = None if budget is None else t0 + float(budget)
        self.cut = False

    def left(self) -> float:
        return math.inf if self.end is None else self.end - time.perf_counter()

    def passed(self) -> bool:
        if self.end is not None and time.perf_counter() >= self.end:
            self.cut = True
        return self.cut


def _route_states(routes, start, goal, per_route: int = 200):
    """States along the routes (rest-to-rest speeds, :func:`~resarm_drake.collocation.
    route_guess`) for the path-biased samples, or None without routes."""
    if not routes:
        return None
    from ..collocation import route_guess
    return np.vstack([route_guess(start, goal, r.q, per_route)[1] for r in routes])


def _map_json(cspace, routes) -> dict:
    return {"grid": list(cspace.shape), "bound_m": cspace.bound,
            "free_share": float(np.mean(cspace.classes == 1)),
            "blocked_share": float(np.mean(cspace.classes == -1)),
            "routes": [r.to_json() for r in routes]}


def _infeasible(arm, steer, scenario, cspace, certificate, out_dir, t_run) -> dict:
    """The answer of a run whose map proves that no motion joins start and goal."""
    from ..files import atomic_write_text, strict_json
    out = dict(scenario.problem_json())
    out.update({
        "steering": steer.name, "settings": scenario.config.to_json(),
        "status": "infeasible", "duration": None, "segments": [], "verified": False,
        "reason": "no motion exists: " + certificate["reason"],
        "certificate": certificate, "cspace": _map_json(cspace, []),
        "iterations": 0, "vertices": 0, "planner_wall_s": 0.0, "seed_wall_s": 0.0,
        "planned": {"status": "infeasible", "duration": None, "segments": []},
        "interrupted": False, "approximate": False, "budget_cut": False,
        "wall_s": time.perf_counter() - t_run,
        "schema_version": SCHEMA_VERSION, "versions": versions(),
    })
    write_errors = []
    if out_dir is not None:
        out["out"] = str(out_dir)
        try:
            from ..plots import plot_cspace
            path = str(out_dir / "cspace.png")
            plot_cspace(arm, cspace, scenario.start_array, scenario.goal_array,
                        certificate=certificate, path=path)
            out["figures"] = {"cspace": path}
            atomic_write_text(out_dir / RESULT_FILE, strict_json(out, indent=1))
        except OSError as exc:
            write_errors.append(f"{out_dir}: {exc}")
    if write_errors:
        out["write_errors"] = write_errors
    out["ok"] = False
    return out


#: Seconds between progress lines when stderr is not a terminal (a log file).
LOG_PROGRESS_EVERY = 10.0


def _progress_line(p, msg, state):
    """Progress of a run: on a terminal one live line with a bar of the budget spent; in a
    log (stderr not a terminal) a plain line every :data:`LOG_PROGRESS_EVERY` seconds."""
    s = p.settings
    elapsed = p.run_elapsed
    if s.time_budget is not None:
        frac = min(1.0, elapsed / s.time_budget)
    else:
        frac = min(1.0, (p.iteration - p.run_start_iteration) / max(1, s.iterations))
    if sys.stderr.isatty():
        width = 20
        bar = "#" * int(round(frac * width))
        sys.stderr.write(f"\r[resarm plan] [{bar:<{width}s}] {100 * frac:3.0f} %  {msg}   ")
        sys.stderr.flush()
    elif elapsed - state.get("last_log", -np.inf) >= LOG_PROGRESS_EVERY:
        state["last_log"] = elapsed
        sys.stderr.write(f"[resarm plan] {elapsed:.0f} s ({100 * frac:.0f} % of the budget)  "
                         f"{msg}\n")
        sys.stderr.flush()


__all__ = ["RESULT_FILE", "InterruptFlag", "plan", "resolve_config", "resumed_config"]

