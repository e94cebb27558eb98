"""Homotopy classes of planned paths and the polish step of a planning run.

A two-dof path's *class* is its motion (push or pull, thesis 6.3.3) and, for
each obstacle, the side on which the end effector passes it: the sign of the
angle the end effector sweeps around the obstacle's centre (``+`` from the
x axis, to the front, towards the y axis, to the right).  Two paths of one
class can be deformed into each other without crossing an obstacle (for the
end effector) and with the same leading link.

``Polisher`` keeps the best verified path of every class, from the
planner's tree and from seeds (collocations along the configuration-space map's
routes snapped to bang-bang, computed in a second process while the planner
runs), each polished
to a local optimum on the true model (``resarm_drake.polish.polish``).
"""

from __future__ import annotations

import time

import numpy as np

from ..controls import Controls
from ..polish import polish, segments_duration

#: Classes whose best tree path is polished at the end of a run (best first).
MAX_CLASSES = 6
#: A snapped collocation with more segments than this is not polished.
MAX_SNAPPED_SEGMENTS = 16
#: Share of the wall time the anytime polish may use while the planner runs.
ANYTIME_SHARE = 0.25
#: A quick polish: two rounds (the second adds the switches where an obstacle binds) of at
#: most 50 SNOPT iterations each.  On the collocation seeds of three scenes it ends within
#: 1e-6 s of the full polish (3 rounds of 300) in a third of its time; every path is
#: polished quickly first and the best of each class in full last.
QUICK = {"rounds": 2, "max_iterations": 50}
#: Seconds of budget a polish needs left to start (past its deadline a polish stops
#: simulating, so its overrun is its last iterations and the re-simulation).
MIN_POLISH_S = 1.0


def end_effector(arm, Q) -> np.ndarray:
    """End-effector positions (x front, y right) [m] of configurations Q (m, ndof)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))[:, :arm.ndof]
    ang = np.cumsum(Q, axis=1)
    L = np.array([link.length for link in arm.params.links])
    return np.column_stack([np.cos(ang) @ L, np.sin(ang) @ L])


def winding_sign(points, centre) -> str:
    """'+' or '-': the sign of the angle a planar path sweeps around ``centre``."""
    p = np.asarray(points, dtype=float) - np.asarray(centre, dtype=float)[None, :]
    ang = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    return "+" if ang[-1] - ang[0] >= 0 else "-"


def path_class(arm, times, states, obstacles=()) -> str:
    """The homotopy class label of a trajectory, e.g. ``"push (0.8,0):+"``."""
    if arm.ndof != 2:
        return "one-dof"
    from ..motion import classify_motion
    label = classify_motion(times, states)
    ee = end_effector(arm, states)
    for o in obstacles:
        label += f" ({o.x:g},{o.y:g}):{winding_sign(ee, (o.x, o.y))}"
    return label


class Polisher:
    """Best verified path per class of one planning problem (``scene``, a
    ``resarm_drake.scene.Scene``); polishes what it is given within ``budget`` (a
    ``resarm_drake.scene.Budget``; None: no deadline).  ``t0``: the ``time.perf_counter()``
    time its timeline counts from (None: now)."""

    def __init__(self, scene, fast=None, h_max: float = 1e-3, budget=None, should_stop=None,
                 t0=None):
        from ..arms.fast import FastArm
        from ..scene import Budget
        self.scene = scene
        self.arm, self.start, self.goal = scene.arm, scene.start, scene.goal
        self.fast = fast or FastArm(scene.arm.params)
        self.h_max = h_max
        self.classes = {}  # label -> entry dict (the best verified path of that class)
        self.log = []  # every polish: source, class, planned and polished durations, wall
        self.wall_s = 0.0
        self.t0 = time.perf_counter() if t0 is None else t0  # the run's start, for the timeline
        #: asked between polish steps (an interrupt flag); True skips what is left
        self.should_stop = should_stop or (lambda: False)
        #: [wall since t0 [s], duration [s], source] each time the best verified path improves
        self.timeline = []
        #: called with the new best entry each time the best verified path improves
        self.on_improve = None
        #: the run's time: a polish needs ``MIN_POLISH_S`` of it left to start, and a running
        #: one stops simulating past its deadline
        self.budget = budget if budget is not None else Budget()
        self._walls = []  # wall time of each polish so far [s]

    def _fits(self) -> bool:
        """Whether a polish fits the time left: at least MIN_POLISH_S, and as long as the
        shortest of the last three took to its first candidate (solved and checked: many
        obstacles make every polish slower).  Its first candidate, not all of it: each
        verified candidate counts at once, and a polish that fails runs all its rounds."""
        return self.budget.left() >= max(MIN_POLISH_S, min(self._walls[-3:], default=0.0))

    def trajectory(self, segments):
        """(times, states) of ``segments`` from the start, by the compiled integrator."""
        tq = np.array([np.atleast_1d(t) for t, _d in segments], dtype=float)
        du = np.array([d for _t, d in segments], dtype=float)
        sim = self.fast.simulate(self.start, tq, du, h_max=self.h_max, record=True)
        return sim.times, sim.states

    def classify(self, segments) -> str:
        return path_class(self.arm, *self.trajectory(segments), self.scene.obstacles)

    def best(self):
        """The fastest entry over all classes (None before the first verified path)."""
        if not self.classes:
            return None
        return min(self.classes.values(), key=lambda e: e["duration"])

    def ranked(self) -> list:
        return sorted(self.classes.values(), key=lambda e: e["duration"])

    def _offer(self, label, duration, segments, source, planned, check, quick=False):
        cur = self.classes.get(label)
        b = self.best()
        improved = b is None or duration < b["duration"] - 1e-12
        if improved:
            self.timeline.append([time.perf_counter() - self.t0, float(duration), source])
        if cur is None or duration < cur["duration"] - 1e-12:
            self.classes[label] = {"class": label, "duration": float(duration),
                                   "segments": [(np.atleast_1d(t).copy(), float(d))
                                                for t, d in segments],
                                   "source": source, "planned": planned, "check": check,
                                   "quick": quick}
        if improved and self.on_improve is not None:
            self.on_improve(self.classes[label])

    def polish_path(self, segments, source: str, feasible_input: bool = True,
                    quick: bool = True):
        """Polish one path (``quick``: ``QUICK``, else in full); keep it if it is the best
        of its class.  Returns the PolishResult (None when the budget left is too short)."""
        if not self._fits():
            self.log.append({"source": source, "status": "skipped: the budget was spent"})
            return None
        t0 = time.perf_counter()
        planned = segments_duration(segments)
        labels = []  # the class of each verified candidate offered, in turn

        def offer(duration, segs, check):
            # each verified candidate at once: the round that follows takes seconds more
            labels.append(self.classify(segs))
            self._offer(labels[-1], duration, segs, source,
                        planned if feasible_input else None, check, quick)

        res = polish(self.arm, self.start, self.goal, segments, self.scene.obstacles,
                     h_max=self.h_max, fast=self.fast, feasible_input=feasible_input,
                     should_stop=self.should_stop, budget=self.budget,
                     on_verified=offer, **(QUICK if quick else {}))
        # an improved polish returns the last candidate it offered: offered and classified
        label = labels[-1] if res.improved else None
        wall = time.perf_counter() - t0
        self.wall_s += wall
        self._walls.append(res.rounds[0]["wall_s"] if res.rounds else wall)
        self.log.append({"source": source, "class": label, "input_s": planned,
                         "polished_s": res.duration if res.improved else None,
                         "status": res.status.value, "quick": quick, "wall_s": wall})
        return res

    def refine(self, limit: int = 6):
        """Polish in full the best path of each class (fastest first, at most ``limit``) that
        was polished quickly; stops when the budget is spent."""
        for entry in self.ranked()[:limit]:
            if not entry.get("quick") or not self._fits() or self.should_stop():
                continue
            entry["quick"] = False  # once
            self.polish_path(entry["segments"], entry["source"] + ", in full", quick=False)

    def add_verified(self, segments, source: str, check):
        """Record an already verified path (e.g. the planner's) without polishing it."""
        label = self.classify(segments)
        self._offer(label, segments_duration(segments), segments, source,
                    segments_duration(segments), check)
        return label

    # ------------------------------------------------------------------ seeds
    def seed_snapped(self, entry: dict):
        """Polish the snapped collocation of ``run`` (if it is usable)."""
        segs = Controls.of(entry.get("segments", []), self.arm.ndof)
        # a collocation that chatters (many sign changes) is a poor local optimum to start
        # from: one such case (36 segments, 2.19 s) took 74 s of polish for nothing
        if 0 < len(segs) <= MAX_SNAPPED_SEGMENTS:
            r = self.polish_path(segs, f"collocation ({entry.get('label', 'linear start')}), "
                                       "snapped", feasible_input=False)
            entry["snapped_polished_s"] = r.duration if r is not None and r.improved else None
        return entry


__all__ = ["MAX_CLASSES", "Polisher", "end_effector", "path_class", "winding_sign"]
