"""``plan()``: one planning run from Python, with the same defaults as ``resarm plan``.

A run is: the problem (arm, start, goal, obstacles) and a
``PlannerConfig`` (the per-arm defaults, a thesis
preset, or either with changes), planned by ``PlanRun``
(the map, the seeds, the tree, the polish of the classes, the verified answer; see
there).  This module is the run folder's layer: the folder's lock, ``settings.json``,
``result.json`` and the figures.

The answer is a ``PlanResult``: ``duration`` /
``segments`` of the best verified path, ``planned`` (the tree's own best), ``polished``
(the best polished path, with its class and source), ``classes`` (best per class,
fastest first), ``collocation``, ``collocation_refined`` and ``route_seeds`` (the seeds),
``settings`` (the resolved configuration) and the run's counters.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .errors import ParameterError, require_number
from .interrupts import InterruptFlag
from .planning.presets import PlannerConfig, resolve_config, resumed_config
from .planning.result import PlanResult

RESULT_FILE = "result.json"
#: Seconds between tree checkpoints (the first comes with the first solution).
CHECKPOINT_EVERY = 30.0
MAX_CHECKPOINT_EVERY = 24 * 3600.0
#: Seconds of warm-up from which it was a compile of the kernels (a fresh install's first
#: run, about a minute), whose time a budget does not count; loading them from numba's
#: cache takes well under this.
COMPILE_S = 5.0
#: The files of a run folder (the figures' names come from the plots).
RUN_FILES = ("settings.json", "arm.yaml", "best.json", "result.json", "checkpoint.npz",
             "tree.png", "cspace.png", "motion.png", "workspace.png", "cost_history.png")


def plan(arm=None, start=None, goal=None, obstacles=(), config: PlannerConfig | None = None, *,
         preset: str | None = None, out_dir=None, resume=None, overwrite: bool = False,
         checkpoint_every: float = CHECKPOINT_EVERY, progress: bool = False,
         all_classes: bool = True, should_stop=None, budget_start: float | None = None,
         problem=None, **settings) -> PlanResult:
    """Plan the fastest verified motion from ``start`` to ``goal``; see the module docstring.

    ``arm``: a name (``"linear1"``, ``"ra1"``, ``"ra2"``), an ArmModel, or a
    ``Scenario`` (the whole problem and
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
    ``budget_start``: the ``time.perf_counter()`` time the time budget counts from (default:
    this call, so that loading the compiled kernels counts; a fresh install's one-time
    compile of them, ``COMPILE_S`` or more, never does).
    ``should_stop``: a callable asked between iterations and polish steps (True
    ends the run, which then verifies and reports as usual); by default Ctrl-C
    and SIGTERM set such a flag for the run's duration (``InterruptFlag``).
    Returns a ``PlanResult``; raises a ResarmError on
    bad input, before any work.

    ``problem``: instead of an arm, the path of a Dynobench problem file (robot
    ``acrobot_v0``), solved on Dynobench's own Euler model within ``time_budget`` (default
    60 s) with ``seed``; returns a ``resarm_drake.dynobench.Solution``.
    """
    if problem is not None:
        return _plan_problem(problem, arm, start, goal, obstacles, config, preset, out_dir,
                             resume, should_stop, settings)
    if arm is None:
        raise ParameterError("plan needs an arm (or a Dynobench problem file: problem=...)")
    from .arms import ArmModel, load_arm
    from .collision import as_obstacles
    from .planning.scenario import Scenario
    t_call = time.perf_counter()
    require_number("checkpoint period [s]", checkpoint_every, 0.0, MAX_CHECKPOINT_EVERY,
                   lo_open=True)
    if budget_start is not None:
        require_number("budget_start (a time.perf_counter() time) [s]", budget_start)
    if should_stop is not None and not callable(should_stop):
        raise ParameterError(f"should_stop must be a callable (asked: stop now?), got "
                             f"{should_stop!r}")
    for name, flag in (("overwrite", overwrite), ("progress", progress),
                       ("all_classes", all_classes)):
        if not isinstance(flag, bool):
            raise ParameterError(f"{name} must be True or False, got {flag!r}")
    obstacles = as_obstacles(obstacles)
    model = arm if isinstance(arm, ArmModel) else None
    resumed = resume is not None
    saved = None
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
    if resumed:
        model = Scenario.load_arm(resume, scenario.arm)  # the arm the run ran on
    elif model is None or model.name != scenario.arm:
        model = load_arm(scenario.arm)
    scenario = scenario.resolved(model)
    # the map first: a certificate that no motion exists needs no compiled kernel (on a
    # fresh install their compile takes a minute or more), and then no steering is built
    early_map = None if resumed else _early_map(model, scenario, t_call)
    steer = None
    if early_map is None or early_map[1] is None:
        if progress and not _kernels_cached(model):
            sys.stderr.write("[resarm plan] the first run after an install compiles the fast "
                             "path: a few minutes more, once (cached for the next runs)\n")
            sys.stderr.flush()
        from .steering import planner_steering
        steer = planner_steering(model, scenario.config.steering)  # no fallbacks
    lock = None
    if out_dir is not None:
        from .files import RunFolderLock, check_writable_folder
        out_dir = check_writable_folder(out_dir, "--out")
        lock = RunFolderLock(out_dir).acquire()  # held for the run's life
        try:
            _prepare_folder(out_dir, resumed, overwrite)
        except BaseException:
            lock.release()
            raise
    checkpoint = None  # a resumed run's checked checkpoint (None: none was written yet)
    if resumed:
        from .planning.checkpoint import check_checkpoint
        checkpoint = check_checkpoint(resume, scenario.problem_json(), saved.config.to_json())
    if progress:
        sys.stderr.write(f"[resarm plan] arm {model.name}, settings {scenario.config.preset}: "
                         "starting (Ctrl-C stops the run and keeps its best path)\n")
        sys.stderr.flush()
    try:
        if should_stop is not None:
            return _run(model, steer, scenario, should_stop, saved, checkpoint, resume, out_dir,
                        progress, all_classes, checkpoint_every,
                        t_call if budget_start is None else budget_start, early_map)
        with InterruptFlag() as stop:
            return _run(model, steer, scenario, stop, saved, checkpoint, resume, out_dir,
                        progress, all_classes, checkpoint_every,
                        t_call if budget_start is None else budget_start, early_map)
    finally:
        if lock is not None:
            lock.release()


def _kernels_cached(model) -> bool:
    """Whether numba's cache holds the arm's heaviest kernels (their index files are
    there), found without importing them: some compile at import.  On a fresh install
    they compile during the first run, minutes beyond its budget.  The cache is beside the
    modules or under ``NUMBA_CACHE_DIR``; one elsewhere (numba's user-wide fallback, for
    a read-only install) is not looked for, and reads as not cached."""
    import os
    from pathlib import Path
    here = Path(__file__).resolve().parent
    simulate = "two_dof._simulate_2dof_impl" if model.ndof == 2 else "one_dof.simulate_1dof"
    kernels = [(here / "arms" / "fast", simulate),
               (here, "fast_collocation.block_defects_and_jacobian")]
    cache_dir = os.environ.get("NUMBA_CACHE_DIR")
    for folder, name in kernels:
        pattern = f"{name}-*.nbi"
        found = (any(Path(cache_dir).rglob(pattern)) if cache_dir
                 else any((folder / "__pycache__").glob(pattern)))
        if not found:
            return False
    return True


def _early_map(arm, scenario, t_call):
    """On the two-dof arm with obstacles: the configuration-space map and its certificate
    (None: a path may exist), before anything else of the run; None elsewhere."""
    if not (arm.ndof == 2 and scenario.obstacles):
        return None
    from .planning.cspace import map_and_certificate
    from .scene import Budget
    seconds = None if scenario.config.iterations is not None else scenario.config.time_budget
    return map_and_certificate(scenario.scene(arm), budget=Budget(seconds, t_call))


def _run(arm, steer, scenario, stop, saved, checkpoint, resume, out_dir, progress, all_classes,
         checkpoint_every, budget_start, early_map=None) -> PlanResult:
    """The run (its seeds' process started first: its imports overlap the warm-up), and its
    answer written to the run folder.  ``steer`` None: ``early_map`` holds a certificate,
    and the run only reports it."""
    from .files import versions
    from .planning.run import PlanRun, seeds_wanted
    background = None
    if steer is not None and seeds_wanted(arm, scenario):
        from .planning.seeds import BackgroundCollocation
        background = BackgroundCollocation()
    try:
        t0 = time.perf_counter()
        if steer is not None:
            _warm_up(arm, steer)
        if time.perf_counter() - t0 >= COMPILE_S:
            budget_start = time.perf_counter()  # a fresh install compiled: not the run's time
        if out_dir is not None and resume is None:
            scenario.save(out_dir, {"versions": versions()})
            scenario.save_arm(out_dir, arm)
        run = PlanRun(arm, steer, scenario, stop, checkpoint=checkpoint,
                      owner=saved.config.to_json() if saved is not None else None,
                      resume=resume, out_dir=out_dir, progress=progress,
                      all_classes=all_classes, checkpoint_every=checkpoint_every,
                      background=background, budget_start=budget_start, early_map=early_map)
        background = None  # the run's now
        result = run.execute()
    finally:
        if background is not None:
            background.close()
    write_errors = list(run.write_errors)
    if out_dir is not None:
        write_errors += write_answer(run, result, out_dir)
    if write_errors:
        result.details["write_errors"] = write_errors
    result.details["ok"] = (result.status.value == "success"
                            and (result.verified or bool(result.get("approximate")))
                            and not write_errors)
    return result


def write_answer(run, result, out_dir) -> list:
    """``result.json`` and the figures of a finished run in ``out_dir``; the write errors
    (the answer is still returned when the folder cannot take it)."""
    from .files import atomic_write_text, strict_json
    result.details["out"] = str(out_dir)
    try:
        atomic_write_text(out_dir / RESULT_FILE, result.dumps(indent=1))
        result.details["figures"] = figures(run, out_dir)
        atomic_write_text(out_dir / RESULT_FILE, strict_json(result.to_json(), indent=1))
    except OSError as exc:  # e.g. the folder went away: the answer is still returned
        run.say(f"warning: cannot write to {out_dir} ({exc}); the answer is printed only")
        return [f"{out_dir}: {exc}"]
    return []


def figures(run, out_dir) -> dict:
    """The run's figures in ``out_dir`` ({name: path})."""
    from .plots import plot_cspace, plot_plan_1dof, plot_plan_2dof
    arm = run.arm
    if run.certificate is not None:
        path = str(out_dir / "cspace.png")
        plot_cspace(arm, run.cspace, run.start, run.goal, certificate=run.certificate, path=path)
        return {"cspace": path}
    if arm.ndof == 1:
        return plot_plan_1dof(arm, run.steer, run.planner, run.optimum, run.check, out_dir)
    from .arms.simulate import resimulate
    reported, best = None, run.best
    if best is not None and best["source"] != "tree":
        sim = resimulate(arm, run.planner.start, best["segments"], max_step=1e-3)
        reported = (f"reported ({best['class']})", sim, best["segments"], best["duration"])
    return plot_plan_2dof(arm, run.planner, run.optimum, run.check, out_dir, run.scene.obstacles,
                          reported, run.cspace, run.routes)


def _plan_problem(problem, arm, start, goal, obstacles, config, preset, out_dir, resume,
                  should_stop, settings):
    """``plan(problem=...)``: a Dynobench problem; the file gives the arm and the states."""
    others = [name for name, v in (("arm", arm), ("start", start), ("goal", goal),
                                   ("obstacles", obstacles or None), ("config", config),
                                   ("preset", preset), ("out_dir", out_dir),
                                   ("resume", resume)) if v is not None]
    unknown = sorted(set(settings) - {"time_budget", "seed"})
    if others or unknown:
        raise ParameterError(f"a Dynobench problem takes time_budget and seed only "
                             f"(got {(others + unknown)[0]})")
    budget = settings.get("time_budget", 60.0)
    budget = require_number("time budget [s]", 60.0 if budget is None else budget, 0.0,
                            lo_open=True)
    seed = settings.get("seed") or 0
    dynobench, parsed, worker = start_problem(problem)
    return dynobench.solve(parsed, budget, seed=int(seed), should_stop=should_stop,
                           worker=worker)


def start_problem(path, prepare=None):
    """(the ``dynobench`` module, the problem of the file ``path``, the ``ChildWorker`` its
    programs run in, to hand to ``dynobench.solve``).  The child starts first, so that its
    imports overlap this process's of ``dynobench``; ``prepare()`` (e.g. making the run
    folder) runs after the problem is read.  The child is ended if either raises."""
    from .interrupts import ChildWorker
    # dynobench.WORKER_WARM_UP, named here so as not to import the module first
    worker = ChildWorker("resarm_drake.dynobench:warm_up")
    try:
        from . import dynobench
        problem = dynobench.read_problem(path)
        if prepare is not None:
            prepare()
    except BaseException:
        worker.close()
        raise
    return dynobench, problem, worker


def _warm_up(arm, steer):
    """Load (on a fresh install: compile, about a minute) the compiled kernels a run uses,
    so that a time budget is spent on planning: the steering, and on the two-dof arm the
    polish's sensitivities and clearance envelopes, and the compiled collocation of the
    seeds (whose process loads it from the cache written here)."""
    from .fast_collocation import warm_up as warm_up_collocation
    warm_up_collocation(arm)
    res = steer(arm.default_start, arm.default_goal)
    if arm.ndof == 2 and res.success:
        from .collision import FastCollisionChecker
        from .polish import polish
        far = [(50.0, 50.0, 0.1)]  # no obstacle near the arm: only the kernels run
        FastCollisionChecker(arm, far).clearance(arm.default_start[None, :2])
        polish(arm, arm.default_start, arm.default_goal, res.segments, far, rounds=1,
               max_iterations=1, fast=steer.fast)


def _prepare_folder(out_dir: Path, resumed, overwrite):
    """Refuse a folder that holds an earlier run (unless ``overwrite``) or files a run did not
    write; with ``overwrite``, remove the earlier run's files."""
    from .files import foreign_entries
    from .planning.checkpoint import BEST_FILE, CHECKPOINT_FILE
    from .planning.scenario import SETTINGS_FILE
    if resumed:
        return
    if (out_dir / SETTINGS_FILE).exists():
        if not overwrite:
            raise ParameterError(f"{out_dir} holds an earlier run: resume it, or overwrite "
                                 "it, or choose another folder")
        from .planning.scenario import ARM_FILE
        for f in (CHECKPOINT_FILE, RESULT_FILE, SETTINGS_FILE, ARM_FILE, BEST_FILE):
            (out_dir / f).unlink(missing_ok=True)
        return
    foreign = foreign_entries(out_dir, RUN_FILES)
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise ParameterError(f"{out_dir} is not empty and holds no run ({shown}): choose an "
                             "empty or new folder")


__all__ = ["RESULT_FILE", "InterruptFlag", "figures", "plan", "resolve_config",
           "resumed_config", "write_answer"]
