"""The seeds of a planning run around obstacles: collocations along the configuration-space
map's routes and from a straight line, snapped to bang-bang, computed in a second process
(``resarm_drake.planning.seed_worker``) while the planner works; the run polishes each
(``resarm_drake.planning.classes.Polisher.seed_snapped``)."""

from __future__ import annotations

import json
import math
import time

import numpy as np

from ..collision import near_obstacles
from ..controls import Controls
from ..polish import snap_to_bang_bang

#: Major iterations of each collocation stage of a seed (an iteration of the compiled
#: collocation costs a few hundredths of a second; good routes converge in far fewer).
ROUTE_ITERATIONS = 500
#: Knots of a seed's collocation: every route is collocated at each in turn.  Which one
#: snaps to a bang-bang path that the polish brings clear differs from scene to scene (on
#: the gap scene of bench_narrow only 41's does; with a 10 s budget on bench_defaults'
#: cases, 61's first gave every seed its best, 41's first cost one seed 12 %).
ROUTE_KNOTS = (61, 41)
#: Knots of the second stage of a seed's collocation, warm-started from the first: obstacle
#: constraints at twice as many knots leave its snapped path less deep in the obstacles, so
#: that the polish brings it clear more often.
REFINE_KNOTS = 121
#: The label of the seed from a straight line.
LINEAR_LABEL = "linear start"
def first_collocation(scene, route=None, knots: int = ROUTE_KNOTS[0]):
    """The collocation of ``scene`` (a ``resarm_drake.scene.Scene``) from a straight line, or
    along ``route`` (configurations (m, 2) of the configuration-space map), around its
    obstacles (the compiled one, ``resarm_drake.fast_collocation.fast_collocate``), and the
    obstacles it kept clear."""
    from ..collocation import linear_guess, route_guess
    from ..fast_collocation import fast_collocate
    if route is None:
        ts, xs = linear_guess(scene.start, scene.goal, knots)
    else:
        ts, xs = route_guess(scene.start, scene.goal, np.asarray(route, dtype=float), knots)
    near = near_obstacles(scene.arm, scene.obstacles, xs)
    col = fast_collocate(scene.arm, scene.start, scene.goal, ts, xs, obstacles=near,
                         max_iterations=ROUTE_ITERATIONS)
    return col, near


def refined_collocation(scene, col, obstacles):
    """The collocation ``col`` of ``scene`` again at ``REFINE_KNOTS`` knots, from its own
    trajectory (times, states and inputs resampled), keeping ``obstacles`` clear."""
    from ..fast_collocation import fast_collocate
    ts = np.linspace(0.0, col.duration, REFINE_KNOTS)
    xs = np.column_stack([np.interp(ts, col.times, c) for c in np.asarray(col.states).T])
    us = np.column_stack([np.interp(ts, col.times, c) for c in np.asarray(col.inputs).T])
    return fast_collocate(scene.arm, scene.start, scene.goal, ts, xs, us, obstacles=obstacles,
                          max_iterations=ROUTE_ITERATIONS)


def usable(col) -> bool:
    return col is not None and bool(col.success) and math.isfinite(col.duration)


def seed_entry(arm, col, init: str, knots: int, wall_s: float) -> dict:
    """A seed's JSON-ready dict: how it began (``init``: ``route``, ``linear``, ``refined
    route``, ``refined linear``), the collocation's knots, duration, status and wall time, and
    ``segments`` of its bang-bang snap in the one JSON form of controls
    (``resarm_drake.controls.Controls.to_json``)."""
    entry = {"init": init, "knots": knots, "duration": col.duration,
             "success": col.success, "status": col.solver_status,
             "wall_s": wall_s, "min_clearance_m": col.min_clearance_m}
    segs = snap_to_bang_bang(col.times, col.inputs, arm.torque_limits) if usable(col) else []
    entry["snapped_segments"] = len(segs)
    entry["segments"] = Controls.json_of(segs)
    return entry


class SeedJobs:
    """Runs the jobs of ``seed_jobs`` in order (in the seeds' process, or inline), keeping
    each first collocation for the other job of its route and knots.  The seed is polished
    and verified on the true model afterwards."""

    def __init__(self, scene):
        self.scene = scene
        self._first = {}  # (knots, route bytes) -> (collocation, obstacles kept clear, wall)

    def _first_of(self, route, knots: int):
        key = (knots, None if route is None else np.asarray(route, dtype=float).tobytes())
        if key not in self._first:
            t0 = time.perf_counter()
            col, near = first_collocation(self.scene, route, knots)
            self._first[key] = (col, near, time.perf_counter() - t0)
        return self._first[key]

    def run(self, job: dict) -> dict:
        """The labelled entry of one job: the first collocation of its route (none: the
        straight line) at its knots, or with ``refine`` that collocation again at
        ``REFINE_KNOTS`` (where the first failed, its entry)."""
        t0 = time.perf_counter()
        route, knots = job.get("route"), job.get("knots", ROUTE_KNOTS[0])
        col, near, first_wall = self._first_of(route, knots)
        init = "linear" if route is None else "route"
        if job.get("refine") and usable(col):
            col, init, knots = (refined_collocation(self.scene, col, near),
                                "refined " + init, REFINE_KNOTS)
        entry = seed_entry(self.scene.arm, col, init, knots,
                           first_wall + time.perf_counter() - t0)
        entry["label"] = job.get("label", LINEAR_LABEL)
        return entry


def seed_jobs(routes) -> list:
    """The jobs of the seeds' process: every route at each of ``ROUTE_KNOTS`` in turn
    (each pass first as it is, which comes soonest, then refined, whose polish comes clear
    more often), then the straight line (as it is, then refined)."""
    jobs = []
    for n, knots in enumerate(ROUTE_KNOTS):
        labels = [f"route {k + 1}: {', '.join(r.sides) or 'direct'}" for k, r in enumerate(routes)]
        labels = labels if n == 0 else [f"{label}, {knots} knots" for label in labels]
        for refine in (False, True):
            jobs += [{"route": r.q, "knots": knots, "refine": refine,
                      "label": f"{label}, refined" if refine else label}
                     for r, label in zip(routes, labels)]
    return jobs + [{"label": LINEAR_LABEL}, {"refine": True, "label": f"{LINEAR_LABEL}, refined"}]


class BackgroundCollocation:
    """``SeedJobs.run`` for each job in a second process, while the planner uses this one.

    The process (``resarm_drake.planning.seed_worker``) starts at once (its imports
    take seconds) and waits for its problem and jobs (``submit``).  Its time is bounded by
    the run: ``close`` ends it when the run is over.  Where no process can be started, the
    jobs run at once, inline.
    """

    def __init__(self):
        import queue
        import subprocess
        import tempfile

        from ..interrupts import module_command
        self.jobs = []
        self.results = []
        self.received = 0
        self.t0 = time.perf_counter()
        self._queue = queue.Queue()
        # its last words, should it end without answering (the run says why)
        self._stderr = tempfile.TemporaryFile()
        try:
            # a session of its own: the terminal's Ctrl-C is the parent's to act on
            cmd, env = module_command("resarm_drake.planning.seed_worker")
            self._proc = subprocess.Popen(
                cmd, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                stderr=self._stderr, text=True, start_new_session=True)
        except OSError:
            self._proc = None

    def submit(self, scene, jobs=None):
        """The problem (a ``resarm_drake.scene.Scene``) and the jobs (once): dicts with an
        optional ``route`` (configurations) and a ``label``; the default is the one
        collocation from a straight line."""
        import threading
        self.jobs = list(jobs) if jobs is not None else [{"label": LINEAR_LABEL}]
        self.t0 = time.perf_counter()
        spec = {"arm": scene.arm.source, "start": scene.start.tolist(),
                "goal": scene.goal.tolist(),
                "obstacles": [[o.x, o.y, o.r] for o in scene.obstacles],
                "jobs": [{k: (np.asarray(v).tolist() if k == "route" else v)
                          for k, v in j.items()} for j in self.jobs]}
        if self._proc is not None and self._proc.poll() is not None:
            self._proc = None  # it ended already
        if self._proc is None:
            runner = SeedJobs(scene)
            self.results.extend(runner.run(job) for job in self.jobs)
            return
        # written from a thread: the spec (the routes) outgrows a pipe's buffer, and the
        # process reads it only once its imports are done
        threading.Thread(target=self._exchange, args=(self._proc, json.dumps(spec) + "\n"),
                         daemon=True).start()

    def _exchange(self, proc, spec):
        """Hand the process its spec, then queue each line it answers."""
        try:
            proc.stdin.write(spec)
            proc.stdin.close()
        except (OSError, ValueError):  # it ended, or close() came first
            return
        stream = proc.stdout
        try:
            for line in stream:
                try:
                    self._queue.put(json.loads(line))
                except ValueError:  # not a seed's line
                    continue
        except (OSError, ValueError):  # closed by close()
            pass

    @property
    def done(self) -> bool:
        return self.received >= len(self.jobs)

    def poll(self) -> list:
        """The seeds' dicts that became ready since the last call (each once)."""
        if self._proc is None:
            r, self.results = self.results, []
            self.received += len(r)
            return r
        import queue
        out = []
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue.Empty:
                break
        self.received += len(out)
        if self.jobs and self.done:
            self.close()
        return out

    def close(self) -> list:
        """End the process if it still runs; one dict per job left unfinished."""
        status = "not finished when the run ended"
        code = None if self._proc is None else self._proc.poll()
        if code:  # it ended on its own, before its jobs were done
            status = f"the seeds' process ended with code {code}: {self._last_words()}"
        left = [{"label": j.get("label", LINEAR_LABEL), "success": False,
                 "status": status,
                 "wall_s": time.perf_counter() - self.t0, "segments": []}
                for j in self.jobs[self.received:]]
        if self._proc is not None:
            if self._proc.poll() is None:
                self._proc.terminate()
            try:
                self._proc.wait(timeout=5)
            except Exception:  # noqa: BLE001 - it did not end on SIGTERM
                self._proc.kill()
                self._proc.wait()
            for stream in (self._proc.stdin, self._proc.stdout):
                try:
                    stream.close()
                except (OSError, ValueError):
                    pass
        self._stderr.close()
        self._proc = None
        self.received = len(self.jobs)
        return left

    def _last_words(self) -> str:
        self._stderr.seek(0)
        lines = self._stderr.read().decode(errors="replace").strip().splitlines()
        return lines[-1] if lines else "(nothing on stderr)"


__all__ = ["LINEAR_LABEL", "BackgroundCollocation", "SeedJobs",
           "first_collocation", "refined_collocation", "seed_entry", "seed_jobs"]
