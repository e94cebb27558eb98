"""One planning run on a resolved scenario, step by step (``PlanRun``).

The steps, each a method:

1. ``PlanRun.map_scene``: on the two-dof arm with obstacles, the configuration-space
   map; a certificate that no motion joins start and goal ends the run at once;
   otherwise the routes around the obstacles.
2. ``PlanRun.seed``: with polish on, the steering's direct answer (verified: the
   optimum when nothing is in the way, and then also with the obstacles); otherwise,
   around the obstacles, the collocations along every route and from a straight line
   (computed in a second process while this one works), each snapped to bang-bang and
   polished around the obstacles (``resarm_drake.polish``) as it comes, the
   shortest of those waiting first.
3. ``PlanRun.grow_tree``: RRT* for the budget left, its path-biased samples drawn
   near the routes and then near the best polished path; whenever the tree's best path
   improves it is polished (anytime, at most a quarter of the wall time).
4. ``PlanRun.polish_classes``: the best tree path of each homotopy class (push /
   pull, side of each obstacle) is polished, then the best of the classes in full.
5. ``PlanRun.report``: the reported path is the best *verified* one: re-simulated
   on the plant (DOP853, 1 ms steps with obstacles) and checked with Drake's geometry.

Files other than the tree's checkpoints (``result.json``, the figures) are the run
folder layer's (``resarm_drake.api``); this module writes none.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from ..controls import Controls
from ..files import SCHEMA_VERSION, versions
from ..scene import Budget
from .result import PlanResult, PlanStatus

#: Share of a time budget kept for the final polish of the classes.
FINAL_POLISH_SHARE = 0.1
#: Seconds of a time budget kept for what follows the deadline: the independent
#: re-simulation of the answer, and writing it.
END_RESERVE_S = 1.0
#: Seconds of a time budget kept, beside END_RESERVE_S, for the figures of a run folder.
FIGURES_RESERVE_S = 1.0
#: The compiled screen of the direct answer: a path this far inside the grown obstacles
#: [m] is not re-simulated to be refused (the compiled and the reference trajectories
#: agree to far better than this).
SCREEN_CLEARANCE_M = 1e-3
#: Seconds between progress lines when stderr is not a terminal (a log file).
LOG_PROGRESS_EVERY = 10.0


def seeds_wanted(arm, scenario) -> bool:
    """Whether a run of ``scenario`` collocates seeds in a second process (so that the
    caller may start that process early)."""
    return arm.ndof == 2 and bool(scenario.obstacles) and bool(scenario.config.polish)


class PlanRun:
    """A run of ``resarm_drake.plan`` on a resolved scenario (see the module docstring).

    ``owner``: a resumed run's saved configuration (JSON), which its checkpoints keep
    belonging to; ``checkpoint``: its checked checkpoint (None: the tree starts afresh);
    ``out_dir``: where the tree's checkpoints go (None: nowhere); ``stop()``: True ends
    the run (it then verifies and reports as usual); ``background``: a started
    ``BackgroundCollocation`` (the seeds' process,
    given its jobs once the routes are known), or None; ``budget_start``: the
    ``time.perf_counter()`` time the time budget counts from (None: now).
    """

    def __init__(self, arm, steer, scenario, stop, *, owner=None, checkpoint=None, resume=None,
                 out_dir=None, progress=False, all_classes=True, checkpoint_every=30.0,
                 background=None, budget_start=None, early_map=None):
        from .runner import region_of
        self.t_run = time.perf_counter()
        self.arm, self.steer = arm, steer
        # its edges: the approximate model
        self.approximate = steer is not None and steer.name == "approx-analytic"
        if self.approximate and scenario.config.polish:
            scenario = scenario.with_settings(polish=False)
        self.scenario, self.config = scenario, scenario.config
        self.scene = scenario.scene(arm)
        self.start, self.goal = self.scene.start, self.scene.goal
        self.region = region_of(arm, self.config)
        self.problem = scenario.problem_json()
        self.stop = stop
        self.owner = owner if owner is not None else self.config.to_json()
        self.checkpoint, self.resume, self.out_dir = checkpoint, resume, out_dir
        self.progress, self.all_classes = progress, all_classes
        self.checkpoint_every = checkpoint_every
        self.background = background
        budget = self.config.time_budget
        # the last verification, the answer's writing and a run folder's figures come after
        # the deadline: they get END_RESERVE_S (and FIGURES_RESERVE_S) of it
        t0 = self.t_run if budget_start is None else min(budget_start, self.t_run)
        reserve = END_RESERVE_S + (FIGURES_RESERVE_S if out_dir is not None else 0.0)
        self.budget = Budget(None if self.config.iterations is not None or budget is None
                             else max(0.5 * budget, budget - reserve), t0)
        self.cspace, self.certificate, self.routes = None, None, []
        self.early_map = early_map  # (map, certificate) computed before the run, or None
        self.optimum = self.polisher = self.planner = self.check = self.tree = None
        self.seeds = []  # the collocation seeds' entries, in the order they came
        self.seed_wall = 0.0
        self.write_errors = []
        self._state = {"polished_cost": None}
        self._threads = None  # numba's threads to restore once the seeds' process ends
        self._rates = {}  # (time, steering calls) when the seeds' process started / ended

    # ------------------------------------------------------------------ helpers
    def say(self, msg):
        if self.progress:
            sys.stderr.write(f"{chr(13) if sys.stderr.isatty() else ''}[resarm plan] {msg}\n")
            sys.stderr.flush()

    def stopped(self) -> bool:
        return self.stop() or self.budget.passed()

    def take_seeds(self, entries):
        """Polish the seeds that came in the order of ``_seed_order`` (those that came
        while the last polish ran wait together: the likeliest to come clear goes first)."""
        for entry in sorted(entries, key=_seed_order):
            self.seeds.append(entry)
            if not self.stop() and not self.budget.passed():
                self.polisher.seed_snapped(entry)
        if entries and self.planner is not None:
            self.guide()

    def poll_seeds(self):
        if self.background is not None and not self.background.done and not self.stop():
            self.take_seeds(self.background.poll())
            if self.background.done:
                self._seeds_ended()

    # the tree's compiled screen (numba, parallel) on one thread while the seeds' process
    # keeps the other core busy: its two threads otherwise wait on each other, several
    # times slower than one thread alone (issue 48)
    def _tree_on_one_thread(self):
        import numba
        self._threads = numba.get_num_threads()
        numba.set_num_threads(1)
        self._rates["seeds_started"] = (time.perf_counter(), self._steer_calls())

    def _seeds_ended(self):
        if self._threads is not None:
            import numba
            numba.set_num_threads(self._threads)
            self._threads = None
            self._rates["seeds_ended"] = (time.perf_counter(), self._steer_calls())

    def _steer_calls(self) -> int:
        return 0 if self.planner is None else int(self.planner.counters.get("steer_calls", 0))

    def _steer_rates(self) -> dict:
        """The tree's steering calls per second while the seeds' process worked (on one
        thread) and after it (on all), as measured in this run."""
        out = {"tree_threads_with_seeds": 1 if "seeds_started" in self._rates else None}
        a, b, c = (self._rates.get(k) for k in ("seeds_started", "seeds_ended", "tree_ended"))
        for key, (p, q) in (("steer_calls_per_s_with_seeds", (a, b or c)),
                            ("steer_calls_per_s_after_seeds", (b, c))):
            out[key] = None if p is None or q is None or q[0] - p[0] < 0.5 else \
                round((q[1] - p[1]) / (q[0] - p[0]), 1)
        return out

    def guide(self):
        """Point the tree's path-biased samples at the best polished path, or, until there
        is one, at the routes."""
        b = self.polisher.best() if self.polisher else None
        if b is not None:
            self.planner.guides = np.asarray(self.polisher.trajectory(b["segments"])[1])
        elif self.route_states is not None:
            self.planner.guides = self.route_states

    def close_background(self):
        if self.background is not None:
            self.background.close()
            self.background = None

    # ------------------------------------------------------------------ steps
    def execute(self) -> PlanResult:
        """Every step; the answer (with each step's wall time in ``step_wall_s``)."""
        steps = {}

        def timed(name, step):
            t0 = time.perf_counter()
            out = step()
            steps[name] = time.perf_counter() - t0
            return out

        try:
            if timed("map", self.map_scene):
                result = self.infeasible()
            else:
                timed("seeds", self.seed)
                timed("tree", self.grow_tree)
                timed("polish_classes", self.polish_classes)
                result = timed("report", self.report)
        finally:
            t0 = time.perf_counter()
            self.close_background()
            steps["close"] = time.perf_counter() - t0
        result.details["step_wall_s"] = steps
        return result

    def map_scene(self) -> bool:
        """The configuration-space map and its routes; True when it proves that no motion
        joins start and goal."""
        if not (self.arm.ndof == 2 and self.scene.obstacles):
            return False
        from .cspace import map_and_certificate
        if self.early_map is not None:
            self.cspace, self.certificate = self.early_map
        else:
            self.cspace, self.certificate = map_and_certificate(self.scene, budget=self.budget)
        if self.certificate is not None:
            self.say(f"no motion exists: {self.certificate['reason']} ({self.cspace.shape[0]} x "
                     f"{self.cspace.shape[1]} cells, bound {1e3 * self.cspace.bound:.2f} mm)")
            return True
        if self.config.polish:
            self.routes = self.cspace.routes(self.start, self.goal)
            self.say(f"configuration-space map: {self.cspace.shape[0]} x {self.cspace.shape[1]} "
                     f"cells, {len(self.routes)} route(s) around the obstacles")
        return False

    def start_background(self):
        """Hand the seeds' process its jobs (one per route, and the straight line): started
        before the direct answer is known, ended at once when that answer clears the
        obstacles."""
        if not (self.config.polish and self.cspace is not None) or self.stop():
            self.close_background()
            return
        from .seeds import BackgroundCollocation, seed_jobs
        jobs = seed_jobs(self.routes)
        if self.background is None:
            self.background = BackgroundCollocation()
        self.background.submit(self.scene, jobs)

    def _may_clear(self, segments) -> bool:
        """Whether the compiled trajectory of ``segments`` may clear the obstacles (a screen
        before the independent verification, which alone says verified: a path the compiled
        model sees 1 mm inside an obstacle is not worth its re-simulation)."""
        if not self.scene.obstacles:
            return True
        _times, states = self.polisher.trajectory(segments)
        return bool(self.scene.checker.clearance(states).min() > -SCREEN_CLEARANCE_M)

    def seed(self):
        """The direct answer, and around the obstacles the seeds (see the module docstring)."""
        self.start_background()
        self.optimum = self.steer(self.start, self.goal)
        if self.config.polish:
            from .classes import Polisher
            self.polisher = Polisher(self.scene, fast=self.steer.fast, h_max=self.steer.h_max,
                                     budget=self.budget, should_stop=self.stopped, t0=self.t_run)
            if self.out_dir is not None:
                self.polisher.on_improve = self.save_best
            if self.resume is not None:
                self.restore_best()
            direct_ok = False
            if self.optimum.success and self._may_clear(self.optimum.segments):
                chk = self.scene.check(self.optimum.segments,
                                       self.steer.goal_tolerance + 1e-6).without_simulation()
                direct_ok = chk.verified
                if direct_ok:
                    self.polisher.add_verified(self.optimum.segments, "direct steering", chk)
            elif self.arm.ndof == 2 and not self.optimum.success and not self.stopped():
                self.seed_within_top_speeds()
            # when the unobstructed optimum clears the obstacles, no path around them is
            # faster: the obstacle seeds are skipped
            if self.background is not None and (direct_ok or self.stop()):
                self.close_background()
            if self.background is not None:
                self.say(f"collocation along {len(self.routes)} route(s) and from a straight "
                         "line around the obstacles (second process) ...")
                self.poll_seeds()
            b = self.polisher.best()
            if b is not None:
                self.say(f"seeds: best {b['duration']:.6f} s ({b['class']}, {b['source']})")
        self.seed_wall = time.perf_counter() - self.t_run

    def seed_within_top_speeds(self):
        """Where the arm's top speeds are what the steering's direct answer fails on: the
        optimum under them (``optimal_motion.within_top_speeds``), kept if it clears the
        obstacles (checked here)."""
        from ..optimal_motion import within_top_speeds
        from ..polish import POLISH_TOLERANCE
        held = within_top_speeds(self.arm, self.steer, self.start, self.goal, self.stopped,
                                 self.budget, steered=self.optimum)
        if held is None:
            return
        chk = self.scene.check(held.segments, POLISH_TOLERANCE).without_simulation()
        if chk.verified:
            self.polisher.add_verified(held.segments, "collocation under the top speeds", chk)

    def save_best(self, entry):
        """The run folder's ``best.json``: the best verified path so far, with the problem
        and the settings it belongs to (a run killed before its end resumes from it)."""
        from .checkpoint import BEST_FILE
        from ..files import atomic_write_text, strict_json
        record = {"problem": self.problem, "owner": self.owner, "duration": entry["duration"],
                  "class": entry["class"], "source": entry["source"],
                  "segments": Controls.json_of(entry["segments"])}
        try:
            atomic_write_text(self.out_dir / BEST_FILE, strict_json(record, indent=1))
        except OSError as exc:  # the run goes on; the answer is still printed and returned
            self.write_errors.append(f"best path: {exc}")

    def restore_best(self):
        """A resumed run's saved best path (``best.json``), verified again before it counts;
        a file of another problem or run, or one that does not verify, is left out."""
        import json as _json

        from .checkpoint import BEST_FILE
        from pathlib import Path
        path = Path(self.resume) / BEST_FILE
        if not path.is_file():
            return
        try:
            record = _json.loads(path.read_text())
            if record["problem"] != self.problem or record["owner"] != self.owner:
                raise ValueError("another problem or run")
            segments = list(Controls.from_json(record["segments"], self.arm.ndof))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            self.say(f"{path} is not this run's best path ({exc}): left out")
            return
        chk = self.scene.check(segments, self.steer.goal_tolerance + 1e-6)
        if chk.verified:
            self.polisher.add_verified(segments, f"resumed ({record['source']})",
                                       chk.without_simulation())
            self.say(f"resumed the saved best path: {record['duration']:.6f} s")
        else:
            self.say(f"{path}: the saved path does not verify again: left out")

    def build_tree(self):
        """The RRT* for the budget left (restored from a resumed run's checkpoint)."""
        from .checkpoint import restore_tree
        from .runner import build_planner
        rrt = self.config.rrt_settings()
        if rrt.time_budget is not None:
            # the seeds' time counts against the run's budget, and the final polish of the
            # classes keeps its share of it (the planner gets at least a second)
            reserve = FINAL_POLISH_SHARE * rrt.time_budget if self.polisher is not None else 0.0
            rrt = dataclasses.replace(rrt, time_budget=max(
                min(1.0, rrt.time_budget), self.budget.left() - reserve))
        self.planner = build_planner(self.arm, self.steer, self.start, self.goal, rrt,
                                     self.region, self.config.velocity_weight,
                                     self.config.metric, self.scene.obstacles,
                                     cspace=self.cspace)
        if self.resume is not None:
            if self.checkpoint is not None:
                restore_tree(self.planner, self.checkpoint)
            else:
                self.say(f"{self.resume} has no checkpoint yet (the run ended before its first "
                         "one): the tree starts afresh")
        self.route_states = _route_states(self.routes, self.start, self.goal)
        self.guide()

    def on_progress(self, p):
        """Between iterations: take the seeds that came, polish an improved tree path
        (within a quarter of the wall time), show progress."""
        self.poll_seeds()
        _, c = p.best_goal()
        polisher = self.polisher
        if polisher is not None and c is not None and c != self._state["polished_cost"] \
                and not self.stop():
            elapsed = time.perf_counter() - self.t_run
            if polisher.wall_s <= 0.25 * elapsed:
                self._state["polished_cost"] = c
                polisher.polish_path(p.result().segments, "tree (anytime)")
                self.guide()
        if self.progress:
            best = "-" if c is None else f"{c:.5f} s"
            b = polisher.best() if polisher else None
            pol = "" if b is None else f"  polished {b['duration']:.5f} s"
            msg = (f"iteration {p.iteration}  vertices {p.n}  tree {best}{pol}  steer "
                   f"{p.counters['steer_successes']}/{p.counters['steer_calls']}")
            _progress_line(p, msg, self._state, self.budget.elapsed(),
                           self.config.time_budget)

    def save_checkpoint(self, p):
        if self.out_dir is not None and not self.write_errors:
            from .checkpoint import save_tree
            try:
                save_tree(p, self.out_dir, self.problem, self.owner)
            except OSError as exc:  # the run goes on; the answer is still printed and returned
                self.write_errors.append(f"checkpoint: {exc}")
                self.say(f"warning: cannot write the checkpoint ({exc}); the run goes on")

    def grow_tree(self):
        """RRT* until the budget, the iterations or a stop; then its best path verified."""
        from .runner import verify_plan
        self.build_tree()
        if self.background is not None and not self.background.done:
            self._tree_on_one_thread()
        try:
            self.planner.run(progress=self.on_progress, checkpoint=self.save_checkpoint,
                             should_stop=self.stopped, checkpoint_every=self.checkpoint_every)
        finally:
            self._rates["tree_ended"] = (time.perf_counter(), self._steer_calls())
            self._seeds_ended()
            if self.background is not None:
                self.take_seeds(self.background.poll())
                self.seeds.extend(self.background.close())
                self.background = None
        self.interrupted = self.stop()
        if self.interrupted:
            self.say("interrupted: verifying and saving the best path so far")
        if self.progress:
            sys.stderr.write("\n")
        # the tree's own best, verified independently
        self.check = verify_plan(self.scene, self.planner)
        self.tree = self.planner.result()

    def polish_classes(self):
        """The best tree path of each class polished (the budget allowing), the best of the
        classes in full; the tree's verified path is offered too."""
        polisher, check, tree = self.polisher, self.check, self.tree
        if polisher is not None and not self.interrupted:
            from .classes import MAX_CLASSES
            seen = {}
            for cost, segs in self.planner.goal_paths():
                label = polisher.classify(segs)
                if label not in seen:
                    seen[label] = (cost, segs)
            for label, (cost, segs) in sorted(seen.items(), key=lambda kv: kv[1][0])[:MAX_CLASSES]:
                if self.budget.passed():
                    break
                polisher.polish_path(segs, f"tree, best of class {label}")
            polisher.refine(MAX_CLASSES)
        if polisher is not None and tree.segments and check is not None and check.verified:
            polisher.add_verified(tree.segments, "tree", check.without_simulation())

    def report(self) -> PlanResult:
        """The answer: the best verified path, the tree's own, the classes, the seeds."""
        out = dict(self.problem)
        out.update(self._run_json())
        out["planned"] = self._planned_json()
        best = self.polisher.best() if self.polisher else None
        if best is not None:
            out.update(self._polished_json(best))
        if self.polisher is not None:  # every polish, verified or not: what the time went to
            out["polish_log"] = self.polisher.log
        from .seeds import LINEAR_LABEL
        for key, label in (("collocation", LINEAR_LABEL),
                           ("collocation_refined", f"{LINEAR_LABEL}, refined")):
            for entry in (e for e in self.seeds if e.get("label") == label):
                out[key] = {k: v for k, v in entry.items() if k != "segments"}
        if self.routes:
            out["route_seeds"] = [{k: v for k, v in e.items() if k != "segments"}
                                  for e in self.seeds
                                  if not e.get("label", "").startswith(LINEAR_LABEL)]
        if self.cspace is not None:
            out["cspace"] = _map_json(self.cspace, self.routes)
        out["budget_cut"] = self.budget.cut
        out.update(self._answer_json(best, out["planned"]))
        out["approximate"] = self.approximate
        out["schema_version"] = SCHEMA_VERSION
        out["versions"] = versions()
        self.best = best
        return PlanResult.from_json(out)

    def _run_json(self) -> dict:
        tree = self.tree
        out = {
            "steering": self.steer.name, "settings": self.config.to_json(),
            "iterations": tree.iterations, "vertices": tree.vertices,
            "history": tree.history, "wall_s": time.perf_counter() - self.t_run,
            "planner_wall_s": tree.wall_s, "seed_wall_s": self.seed_wall,
            "goal_tolerance": self.planner.settings.goal_tolerance,
            "optimum": self.optimum.duration if self.optimum.success else None,
            "interrupted": self.interrupted, **self._steer_rates(),
        }
        for k in ("steer_calls", "steer_successes", "rewire_attempts", "rewire_successes",
                  "goal_attempts", "goal_successes"):
            out[k] = tree.counters.get(k, 0)
        return out

    def _planned_json(self) -> dict:
        tree, check = self.tree, self.check
        planned = {"status": tree.status.value, "duration": tree.duration,
                   "segments": Controls.json_of(tree.segments),
                   "final_state": tree.path[-1].tolist() if tree.segments else None}
        if check is not None:
            planned.update(check.to_json())
        if check is not None and check.simulation is not None:
            planned["resim_final_state"] = check.final_state.tolist()
            if self.arm.ndof == 2:
                from .classes import path_class
                sim = check.simulation
                planned["class"] = path_class(self.arm, sim.times, sim.states,
                                              self.scene.obstacles)
        return planned

    def _polished_json(self, best) -> dict:
        polisher = self.polisher
        out = {"polished": {"duration": best["duration"], "class": best["class"],
                            "source": best["source"],
                            "segments": Controls.json_of(best["segments"]),
                            **best["check"].to_json()}}
        if self.all_classes:
            out["classes"] = [{"class": e["class"], "duration": e["duration"],
                               "source": e["source"], **_class_counts(polisher.log, e["class"]),
                               "segments": Controls.json_of(e["segments"]),
                               **e["check"].to_json()} for e in polisher.ranked()]
        out["timeline"] = polisher.timeline
        out["polish_wall_s"] = polisher.wall_s
        return out

    def _answer_json(self, best, planned) -> dict:
        """The reported path: the best verified one (else the tree's, as it is)."""
        if best is not None:
            out = dict(status=PlanStatus.SUCCESS.value, duration=best["duration"],
                       segments=Controls.json_of(best["segments"]), verified=True,
                       source=best["source"], **{k: v for k, v in best["check"].to_json().items()
                                                 if k != "verified"})
            if self.arm.ndof == 2:
                out["motion"] = best["class"].split()[0]
                out["class"] = best["class"]
            return out
        check = self.check
        out = dict(status=self.tree.status.value, duration=self.tree.duration,
                   segments=planned["segments"],
                   verified=bool(check is not None and check.verified), source="tree")
        if check is not None:
            out.update({k: v for k, v in check.to_json().items() if k != "verified"})
            if self.arm.ndof == 2:
                out["motion"] = planned["class"].split()[0]
        return out

    def infeasible(self) -> PlanResult:
        """The answer of a run whose map proves that no motion joins start and goal."""
        self.interrupted = False
        out = dict(self.problem)
        out.update({
            # no steering was built (the map came first): a two-dof arm's default is bang-bang
            "steering": self.steer.name if self.steer is not None else
            (self.config.steering or "bang-bang"),
            "settings": self.config.to_json(),
            "status": PlanStatus.INFEASIBLE.value, "duration": None, "segments": [],
            "verified": False, "reason": "no motion exists: " + self.certificate["reason"],
            "certificate": self.certificate, "cspace": _map_json(self.cspace, []),
            "iterations": 0, "vertices": 0, "planner_wall_s": 0.0, "seed_wall_s": 0.0,
            "planned": {"status": PlanStatus.INFEASIBLE.value, "duration": None,
                        "segments": []},
            "interrupted": False, "approximate": False, "budget_cut": False,
            "wall_s": time.perf_counter() - self.t_run,
            "schema_version": SCHEMA_VERSION, "versions": versions(),
        })
        self.best = None
        return PlanResult.from_json(out)


def _class_counts(log, label: str) -> dict:
    """How many of the run's polishes ended verified in class ``label``: all of them, and of
    those how many started from a collocation seed (the rest from tree paths)."""
    mine = [e for e in log if e.get("class") == label]
    return {"polished_paths": len(mine),
            "seeds": sum(1 for e in mine if str(e.get("source", "")).startswith("collocation"))}


def _seed_order(entry) -> tuple:
    """A seed's place in the polish order: refined collocations first (their polish comes
    clear more often), then by the collocation's duration (failed ones last)."""
    d = entry.get("duration")
    usable = entry.get("success") and entry.get("segments") and d is not None and math.isfinite(d)
    return (not str(entry.get("init", "")).startswith("refined"),
            float(d) if usable else math.inf)


def _route_states(routes, start, goal, per_route: int = 200):
    """States along the routes (rest-to-rest speeds, ``
    route_guess``) for the path-biased samples, or None without routes."""
    if not routes:
        return None
    from ..collocation import route_guess
    return np.vstack([route_guess(start, goal, r.q, per_route)[1] for r in routes])


def _map_json(cspace, routes) -> dict:
    return {"grid": list(cspace.shape), "bound_m": cspace.bound,
            "free_share": float(np.mean(cspace.classes == 1)),
            "blocked_share": float(np.mean(cspace.classes == -1)),
            "routes": [r.to_json() for r in routes]}


def _progress_line(p, msg, state, elapsed: float, budget: float | None):
    """Progress of a run: on a terminal one live line with a bar of the budget spent; in a
    log (stderr not a terminal) a plain line every ``LOG_PROGRESS_EVERY`` seconds.
    ``elapsed``: seconds since the run's ``budget`` (the user's, None: iterations) started
    counting."""
    s = p.settings
    if budget is not None:
        frac = min(1.0, elapsed / budget)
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


__all__ = ["PlanRun", "seeds_wanted"]
