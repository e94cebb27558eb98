"""RRT* for kinodynamic time-optimal planning (thesis Algorithms 1 and 2, 3.2, 5.5.2).

The planner sees only the interfaces of ``resarm_drake.planning.interfaces``
(checked when it is built):

* ``sampler.sample(goal_in_tree) -> (state, is_goal)``, ``sampler.sample_uniform(m)``,
  its bounds ``lower``, ``upper`` and generator ``rng``
* ``metric(X, x) -> distances`` (vectorized over the rows of X)
* ``steer(x_from, x_to[, max_duration]) -> SteerResult``, with
  ``steer.time_lower_bound(x, X)`` (an admissible bound used to skip hopeless
  connection attempts), ``steer.estimate``, ``steer.propagate(x, torques,
  durations)`` (re-apply an edge's controls), ``steer.prescreen`` /
  ``clear_prescreen`` (batched rewiring), ``exact_connections`` and
  ``accepts_budget``
* ``validity.edge_valid(states, q_min, q_max) -> bool`` and ``needs_states``

Each iteration samples a state, finds the vertices within the cutoff
distance, keeps the k nearest, chooses as parent the one giving the lowest
cost to come (steering from each, best first by cost plus lower bound),
adds the new vertex, then rewires the k nearest through it.  A rewire
changes a vertex's parent and, when the steering is numerical (edges end
within the goal tolerance, not exactly on the target), re-applies the
controls of every edge in the vertex's subtree from the new states (thesis
5.5.2), so that every stored edge, simulated from its parent's stored state,
reproduces its child's stored state.  Costs are durations [s]; a rewire
shifts the cost of the whole subtree by the same amount.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, require_int, require_number
from .interfaces import check_parts
from .result import PlanStatus
from .sampling import InformedSampler, PathBiasedSampler


@dataclass(frozen=True)
class RRTStarSettings:
    """Settings of one RRT* run (thesis Tables in 4.4.3 and 5.5.3)."""

    iterations: int | None = 1000  # stop after this many iterations (None: no limit)
    time_budget: float | None = None  # stop after this many seconds of wall time
    neighbors: int = 200  # k nearest neighbours tried in choose-parent and rewire
    cutoff: float | None = 0.5  # no connection attempts beyond this metric distance (None: none)
    goal_bias: float = 0.1  # probability of sampling the goal while it is not in the tree
    goal_tolerance: float = 1e-4  # a vertex this close to the goal (metric) is a goal vertex
    seed: int = 0  # the random seed; the same seed gives the same tree
    informed: bool = False  # once a solution exists, sample only states that could improve it
    estimate_margin: float | None = None  # skip a steer call whose estimate loses by this [s]
    variant: str = "standard"  # "standard" (Algorithms 1-2) or "greedy" (thesis 6.6)
    connect: str = "k-nearest"  # "nearest": the nearest vertex first (6.5), or all k nearest
    path_bias: float = 0.0  # once a solution exists, this share of samples lies near the best path
    batch: bool = True  # screen a rewire's connection attempts in one call (steering.prescreen)
    steer_budget: bool = True  # pass each attempt the time it must beat; False: steer in full
    propagate: float = 0.0  # share of failed samples answered by a random bang-bang extension

    def __post_init__(self):
        def put(name, value):  # frozen: the checked value replaces the given one
            object.__setattr__(self, name, value)

        if self.iterations is None and self.time_budget is None:
            raise ParameterError("give an iteration count or a time budget")
        if self.iterations is not None:
            put("iterations", require_int("iterations", self.iterations, 1, MAX_ITERATIONS))
        if self.time_budget is not None:
            put("time_budget", require_number("time budget [s]", self.time_budget, 0.0,
                                              MAX_TIME_BUDGET, lo_open=True))
        put("neighbors", require_int("neighbors", self.neighbors, 1, MAX_NEIGHBORS))
        if self.cutoff is not None:
            put("cutoff", require_number("cutoff", self.cutoff, 0.0, MAX_CUTOFF, lo_open=True))
        put("goal_bias", require_number("goal bias", self.goal_bias, 0.0, 1.0))
        put("goal_tolerance", require_number("goal tolerance", self.goal_tolerance, 0.0, 1.0,
                                             lo_open=True))
        put("seed", require_int("seed", self.seed, 0, MAX_SEED))
        if not isinstance(self.informed, (bool, np.bool_)):
            raise ParameterError(f"informed must be True or False, got {self.informed!r}")
        if self.estimate_margin is not None:
            put("estimate_margin", require_number("estimate margin [s]", self.estimate_margin,
                                                  0.0, MAX_ESTIMATE_MARGIN))
        if self.variant not in ("standard", "greedy"):
            raise ParameterError(f"variant must be 'standard' or 'greedy', got {self.variant!r}")
        if self.connect not in ("nearest", "k-nearest"):
            raise ParameterError(f"connect must be 'nearest' or 'k-nearest', got {self.connect!r}")
        for name in ("batch", "steer_budget"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParameterError(f"{name} must be True or False, got {getattr(self, name)!r}")
        put("path_bias", require_number("path bias", self.path_bias, 0.0, 1.0))
        put("propagate", require_number("propagate share", self.propagate, 0.0, 1.0))
        if self.path_bias >= 1.0:
            raise ParameterError(f"path bias must lie in [0, 1), got {self.path_bias}")


#: Ranges of the settings: beyond them a value is a typo, not a request (30 days of wall
#: time, a billion iterations, a million neighbours, a cutoff of a million).
MAX_TIME_BUDGET = 30 * 24 * 3600.0
MAX_ITERATIONS = 10 ** 9
MAX_NEIGHBORS = 10 ** 6
MAX_CUTOFF = 1e6
MAX_ESTIMATE_MARGIN = 1e3
MAX_SEED = 2 ** 63 - 1


@dataclass
class TreeResult:
    """The tree's best start-to-goal trajectory, with the anytime history (what
    ``RRTStar.run`` returns; ``resarm_drake.planning.result.PlanResult`` is what
    ``resarm_drake.plan`` returns)."""

    status: PlanStatus  # SUCCESS when a goal vertex exists, else NO_SOLUTION
    duration: float | None  # best cost [s]
    segments: list  # [(torque vector, duration), ...] from the start
    path: np.ndarray  # vertex states along the best path, (m, 2n)
    history: list  # [[wall_s, iteration, cost], ...] at each improvement
    iterations: int
    vertices: int
    counters: dict = field(default_factory=dict)
    wall_s: float = 0.0


class RRTStar:
    """Anytime RRT* over the interfaces described in the module docstring."""

    def __init__(self, start, goal, steer, metric, sampler, validity, settings: RRTStarSettings):
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        check_parts(steer, metric, sampler, validity)
        self.steer, self.metric, self.sampler, self.validity = steer, metric, sampler, validity
        self.informed_sampler = InformedSampler(sampler, steer.time_lower_bound, start, goal)
        self.path_sampler = PathBiasedSampler(sampler)
        self.settings = settings
        self.rng = sampler.rng
        nx = self.start.size
        self._X = np.zeros((1024, nx))
        self._X[0] = self.start
        self.n = 1
        self.parent = [-1]
        self.cost = [0.0]
        self.edges = [None]  # (torques (m, n), durations (m,)) into each vertex
        self.children = [set()]
        self.goal_vertices = []
        self.iteration = 0
        self.history = []
        self._path_states = (None, None)  # (best cost, states along the best path) cache
        #: States of paths found outside the tree (e.g. polished local optima): path-biased
        #: samples are drawn near them too, so the tree grows towards their classes.
        self.guides = None
        self.wall_offset = 0.0  # wall time of earlier runs when resumed
        self.run_start_iteration = 0  # the iteration count when the current run began
        self.counters = {"steer_calls": 0, "steer_successes": 0, "rewire_attempts": 0,
                         "rewire_successes": 0, "samples_beyond_cutoff": 0, "pruned_by_bound": 0}
        if self.metric(self.start[None, :], self.goal)[0] <= settings.goal_tolerance:
            self.goal_vertices.append(0)

    # ---------------------------------------------------------------- tree access
    @property
    def states(self) -> np.ndarray:
        return self._X[: self.n]

    def best_goal(self):
        if not self.goal_vertices:
            return None, None
        v = min(self.goal_vertices, key=lambda i: self.cost[i])
        return v, self.cost[v]

    def _add_vertex(self, x, parent, cost, edge):
        if self.n == self._X.shape[0]:
            self._X = np.vstack([self._X, np.zeros_like(self._X)])
        self._X[self.n] = x
        self.parent.append(parent)
        self.cost.append(cost)
        self.edges.append(edge)
        self.children.append(set())
        self.children[parent].add(self.n)
        self.n += 1
        return self.n - 1

    def _is_ancestor(self, a, v):
        while v != -1:
            if v == a:
                return True
            v = self.parent[v]
        return False

    # ----------------------------------------------------------------- one step
    def _connect(self, v, x, budget=None):
        """Steer from vertex v to x; the edge if it succeeds and is valid.

        ``budget``: the edge is only useful if shorter than this [s]; a
        steering function with ``accepts_budget`` may then give up early
        (it reports no trajectory rather than a longer one).
        """
        self.counters["steer_calls"] += 1
        if budget is not None and self.steer.accepts_budget and self.settings.steer_budget:
            res = self.steer(self._X[v], x, max_duration=budget)
            if res.info.get("beyond_budget"):
                self.counters["beyond_budget"] = self.counters.get("beyond_budget", 0) + 1
        else:
            res = self.steer(self._X[v], x)
        if not res.success or not self.validity.edge_valid(res.states):
            return None
        self.counters["steer_successes"] += 1
        return res

    def step(self):
        """One RRT* iteration (sample, choose parent, add, rewire).

        Variants (settings): ``connect="nearest"`` tries the nearest vertex
        first and drops the sample when that fails (thesis 6.5, approach 1);
        ``variant="greedy"`` (thesis 6.6) samples without goal bias, tries
        the start first and keeps it as the parent when that succeeds (no
        choose-parent), and tries the goal from every new vertex.  The cutoff
        applies to every attempt (the start, the neighbours and the goal);
        ``cutoff=None`` is the thesis's greedy run without one (6.6), a cutoff
        its final configuration (6.9, greedy + cutoff 1.0).
        """
        s = self.settings
        greedy = s.variant == "greedy"
        self.iteration += 1
        if (s.path_bias > 0 and (self.goal_vertices or self.guides is not None)
                and self.rng.random() < s.path_bias):
            x_rand, is_goal = self._sample_near_path(), False
        elif greedy:
            x_rand, is_goal = self.sampler.sample_uniform(1)[0], False
        else:
            x_rand, is_goal = self._sample()
        if x_rand is None:
            return
        d = self.metric(self.states, x_rand)
        cutoff = np.inf if s.cutoff is None else s.cutoff
        within = np.flatnonzero(d <= cutoff)
        if within.size == 0:
            self.counters["samples_beyond_cutoff"] += 1
            return
        near = within[np.argsort(d[within])[: s.neighbors]]
        costs = np.asarray(self.cost)[near]
        lb = self.steer.time_lower_bound(self.states[near], x_rand)
        order = np.argsort(costs + lb)
        best = None
        if greedy and d[0] <= cutoff:
            res0 = self._connect(0, x_rand)
            if res0 is not None:
                best = (res0.duration, 0, res0)
                order = []  # the start is the parent: no choose-parent
        elif s.connect == "nearest":
            v0 = int(near[0])
            res0 = self._connect(v0, x_rand)
            if res0 is None:
                return  # the nearest vertex cannot reach the sample: drop it
            best = (self.cost[v0] + res0.duration, v0, res0)
            order = [i for i in order if int(near[i]) != v0]
        for i in order:
            v = int(near[i])
            if best is not None and costs[i] + lb[i] >= best[0]:
                self.counters["pruned_by_bound"] += len(order) - list(order).index(i)
                break
            if best is not None and self._estimate_loses(v, x_rand, best[0] - costs[i]):
                continue
            res = self._connect(v, x_rand, None if best is None else best[0] - costs[i])
            if res is None:
                continue
            c = self.cost[v] + res.duration
            if best is None or c < best[0]:
                best = (c, v, res)
        if best is None:
            if s.propagate > 0 and self.rng.random() < s.propagate:
                self._propagate_towards(int(near[0]))
            return
        c_new, v_par, res = best
        edge = (res.torques, res.durations)
        x_new = x_rand.copy() if self.steer.exact_connections else res.final_state.copy()
        new = self._add_vertex(x_new, v_par, c_new, edge)
        if self.metric(x_new[None, :], self.goal)[0] <= s.goal_tolerance:
            self.goal_vertices.append(new)
        elif greedy:
            self._try_goal(new)
        self._rewire(new, near)
        self._record()

    #: Durations [s] of a random extension: drawn log-uniformly in this range.
    PROPAGATE_DURATIONS = (0.01, 0.15)

    def _propagate_towards(self, v):
        """Where no steering connects (a narrow passage), extend vertex v by a random
        bang-bang control held for a random time (forward propagation, as SST does): every
        torque at +-its limit, the edge kept when it stays valid.  The tree then grows into
        regions that two-point steering does not reach from its vertices."""
        tmax = np.asarray(self.steer.arm.torque_limits, dtype=float)
        torques = (self.rng.choice((-1.0, 1.0), size=tmax.size) * tmax)[None, :]
        a, b = np.log(self.PROPAGATE_DURATIONS[0]), np.log(self.PROPAGATE_DURATIONS[1])
        durations = np.array([float(np.exp(self.rng.uniform(a, b)))])
        self.counters["propagations"] = self.counters.get("propagations", 0) + 1
        xf, lo, hi, xs = self.steer.propagate(self._X[v], torques, durations, with_states=True)
        if not self.validity.edge_valid(xs) or not self.sampler.contains(xf):
            return None
        self.counters["propagation_successes"] = self.counters.get("propagation_successes",
                                                                   0) + 1
        new = self._add_vertex(np.asarray(xf, dtype=float).copy(), v,
                               self.cost[v] + float(durations[0]), (torques, durations))
        if self.metric(self._X[new][None, :], self.goal)[0] <= self.settings.goal_tolerance:
            self.goal_vertices.append(new)
        elif self.settings.variant == "greedy":
            self._try_goal(new)
        self._record()
        return new

    def _try_goal(self, v):
        """Greedy variant: steer from vertex v to the goal; add a goal vertex if it succeeds."""
        _, best = self.best_goal()
        if self.settings.cutoff is not None and \
                self.metric(self._X[v][None, :], self.goal)[0] > self.settings.cutoff:
            return  # the goal lies beyond the cutoff distance
        lb = float(self.steer.time_lower_bound(self._X[v], self.goal[None, :])[0])
        if best is not None and self.cost[v] + lb >= best:
            return
        self.counters["goal_attempts"] = self.counters.get("goal_attempts", 0) + 1
        res = self._connect(v, self.goal, None if best is None else best - self.cost[v])
        if res is None:
            return
        x_g = self.goal.copy() if self.steer.exact_connections else res.final_state.copy()
        g = self._add_vertex(x_g, v, self.cost[v] + res.duration, (res.torques, res.durations))
        self.goal_vertices.append(g)
        self.counters["goal_successes"] = self.counters.get("goal_successes", 0) + 1

    def _estimate_loses(self, v, x, budget) -> bool:
        """True if the steering's cheap estimate from v to x exceeds ``budget`` by the margin."""
        m = self.settings.estimate_margin
        if m is None:
            return False
        if self.steer.estimate(self._X[v], x) >= budget + m:
            self.counters["skipped_by_estimate"] = self.counters.get("skipped_by_estimate", 0) + 1
            return True
        return False

    def _rewire(self, new, near):
        c_new = self.cost[new]
        lb = self.steer.time_lower_bound(self._X[new], self.states[near])
        batch = self.settings.batch
        if batch:
            # batched connection attempts: the first screen of every rewire the checks below
            # let through, in one compiled call; a call whose target or budget has changed
            # by the time it is made (an earlier rewire of this pass moved it) screens afresh,
            # so the tree is the one of one-by-one calls (tests/test_rrt_star.py)
            targets = [int(w) for i, w in enumerate(near)
                       if self._may_rewire(new, int(w), c_new, lb[i])]
            budgets = ([self.cost[w] - c_new for w in targets] if self.settings.steer_budget
                       else None)  # as _connect will call it
            if len(targets) > 1 and self.steer.prescreen(self._X[new], self._X[targets],
                                                         budgets):
                self.counters["prescreened"] = self.counters.get("prescreened", 0) + len(targets)
        try:
            self._rewire_each(new, near, c_new, lb)
        finally:
            if batch:
                self.steer.clear_prescreen()

    def _may_rewire(self, new, w, c_new, lb_w) -> bool:
        """Whether vertex w may be rewired through ``new``: not its parent, the bound does
        not rule it out, and not an ancestor of ``new`` (no cycle)."""
        return (w != self.parent[new] and c_new + lb_w < self.cost[w] - 1e-12
                and not self._is_ancestor(w, new))

    def _rewire_each(self, new, near, c_new, lb):
        for i, w in enumerate(near):
            w = int(w)
            if not self._may_rewire(new, w, c_new, lb[i]):
                continue
            if self._estimate_loses(new, self._X[w], self.cost[w] - c_new):
                continue
            self.counters["rewire_attempts"] += 1
            res = self._connect(new, self._X[w], self.cost[w] - c_new)
            if res is None or c_new + res.duration >= self.cost[w] - 1e-12:
                continue
            x_w = self._X[w].copy() if self.steer.exact_connections else res.final_state.copy()
            updates = self._propagate_subtree(w, x_w)
            if updates is None:
                continue  # a re-applied child edge would leave the joint limits
            delta = c_new + res.duration - self.cost[w]
            self.children[self.parent[w]].discard(w)
            self.parent[w] = new
            self.children[new].add(w)
            self.edges[w] = (res.torques, res.durations)
            for u, xu in updates:
                self._X[u] = xu
            stack = [w]
            while stack:
                u = stack.pop()
                self.cost[u] += delta
                stack.extend(self.children[u])
            self.counters["rewire_successes"] += 1
        # goal vertices can drift onto / off the goal when their states are re-applied
        tol = self.settings.goal_tolerance
        self.goal_vertices = [g for g in self.goal_vertices
                              if self.metric(self._X[g][None, :], self.goal)[0] <= tol]

    def _propagate_subtree(self, w, x_w):
        """New states of w's subtree when w moves to x_w; None if an edge becomes invalid."""
        updates = [(w, x_w)]
        if self.steer.exact_connections:
            return updates
        new_state = {w: x_w}
        stack = [w]
        while stack:
            u = stack.pop()
            for c in self.children[u]:
                torques, durations = self.edges[c]
                if self.validity.needs_states:  # obstacles: check the states
                    xc, lo, hi, xs = self.steer.propagate(new_state[u], torques, durations,
                                                          with_states=True)
                else:
                    xc, lo, hi = self.steer.propagate(new_state[u], torques, durations)
                    xs = np.zeros((0, xc.size))
                if not self.validity.edge_valid(xs, lo, hi):
                    return None
                new_state[c] = xc
                updates.append((c, xc))
                stack.append(c)
        return updates

    def _sample(self):
        """A sample; with ``informed``, one whose cost bound could beat the best solution.

        The bound is the steering's admissible time bound start -> x -> goal
        (informed RRT*, Gammell et al. 2014); it only removes samples that
        cannot lie on a better path, so the optimum stays reachable.
        """
        _, best = self.best_goal()
        if not self.settings.informed or best is None:
            return self.sampler.sample(bool(self.goal_vertices))
        x = self.informed_sampler.sample(best)
        if x is None:
            self.counters["informed_rejections"] = self.counters.get("informed_rejections", 0) + 1
        return x, False

    def _best_path_states(self):
        """States along the best path (its edges re-applied with their recorded states), cached."""
        _, c = self.best_goal()
        if self._path_states[0] == c:
            return self._path_states[1]
        xs, x = [self.start[None, :]], self.start
        for u in self._best_chain():
            torques, durations = self.edges[u]
            _xf, _lo, _hi, st = self.steer.propagate(x, torques, durations, with_states=True)
            xs.append(np.atleast_2d(st))
            x = self._X[u]
            xs.append(x[None, :])
        states = np.vstack(xs)
        self._path_states = (c, states)
        return states

    def _chain(self, v):
        """The vertices from the start (excluded) to vertex v, in order."""
        chain = []
        while v is not None and v > 0:
            chain.append(v)
            v = self.parent[v]
        return chain[::-1]

    def _best_chain(self):
        return self._chain(self.best_goal()[0])

    def _chain_segments(self, chain):
        """The controls [(torque, duration), ...] along a chain of vertices."""
        segs = []
        for u in chain:
            torques, durations = self.edges[u]
            segs += [(np.asarray(t).copy(), float(d)) for t, d in zip(torques, durations)]
        return segs

    def _sample_near_path(self):
        """A state near the best path and the guides (``PathBiasedSampler``); the rest of
        the samples stay uniform, so asymptotic optimality is kept."""
        states = self._best_path_states() if self.goal_vertices else None
        if self.guides is not None:
            states = self.guides if states is None else np.vstack([states, self.guides])
        self.counters["path_samples"] = self.counters.get("path_samples", 0) + 1
        return self.path_sampler.sample(states)

    def _record(self):
        _, c = self.best_goal()
        if c is not None and (not self.history or c < self.history[-1][2] - 1e-12):
            self.history.append([self.wall_offset + time.perf_counter() - self._t0, self.iteration, c])

    # ---------------------------------------------------------------------- run
    def run(self, progress=None, checkpoint=None, checkpoint_every: float = 30.0,
            should_stop=None, until=None, on_improvement=None) -> TreeResult:
        """Iterate until the iteration count or the time budget is spent.

        ``progress(planner)`` is called after the first iteration and then about every
        second; ``checkpoint(planner)``
        as soon as the first solution is found, then every ``checkpoint_every``
        seconds and at the end (also on Ctrl-C).
        ``should_stop()`` is asked before every iteration: True ends the run there
        (an interrupt as a flag, never raised inside a solver callback).
        ``until(planner)`` is asked after every iteration: True ends the run (e.g. once
        the best cost is close enough); ``on_improvement(planner, cost)`` is called
        whenever the best cost improves (the time is ``planner.history[-1][0]``).
        The wall clock of ``history`` runs on across calls (``wall_offset``).
        """
        s = self.settings
        self._t0 = time.perf_counter()
        last_c = self._t0
        last_p = -math.inf  # the first progress report comes after the first iteration
        self.run_start_iteration = start_iter = self.iteration
        try:
            while True:
                if should_stop is not None and should_stop():
                    break
                if s.iterations is not None and self.iteration - start_iter >= s.iterations:
                    break
                now = time.perf_counter()
                if s.time_budget is not None and now - self._t0 >= s.time_budget:
                    break
                solved = bool(self.goal_vertices)
                n_hist = len(self.history)
                self.step()
                if on_improvement is not None and len(self.history) > n_hist:
                    on_improvement(self, self.history[-1][2])
                if until is not None and until(self):
                    break
                if progress and now - last_p >= 1.0:
                    progress(self)
                    last_p = now
                if checkpoint and (now - last_c >= checkpoint_every
                                   or (not solved and self.goal_vertices)):
                    checkpoint(self)
                    last_c = now
        finally:
            self.wall_offset += time.perf_counter() - self._t0
            if checkpoint:
                checkpoint(self)
        return self.result()

    @property
    def run_elapsed(self) -> float:
        """Wall time of the current (or last) ``run`` so far [s]."""
        return time.perf_counter() - self._t0

    def goal_paths(self, limit: int = 200) -> list:
        """[(cost, segments)] of the ``limit`` cheapest goal vertices' paths, cheapest first."""
        return [(self.cost[g], self._chain_segments(self._chain(g)))
                for g in sorted(self.goal_vertices, key=lambda i: self.cost[i])[:limit]]

    def result(self) -> TreeResult:
        v, c = self.best_goal()
        chain = self._chain(v)
        segs = self._chain_segments(chain)
        path = [self._X[0].copy()] + [self._X[u].copy() for u in chain]
        status = PlanStatus.SUCCESS if c is not None else PlanStatus.NO_SOLUTION
        return TreeResult(status, c, segs, np.array(path), [list(h) for h in self.history],
                          self.iteration, self.n, dict(self.counters), self.wall_offset)
