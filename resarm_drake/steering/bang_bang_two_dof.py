"""Three-switch bang-bang steering for the two-dof arm (thesis 6.3.2).

A candidate is a set of initial torque signs (++, +-, -+, --) and a switch
sequence of three switches, each naming the motor that flips (111 ... 222):
32 candidates, each a sequence of four torque vectors at +-Tmax.  Each
candidate is one Drake ``MathematicalProgram`` over the four segment
durations t in [0, T_SEGMENT_MAX]:

    find t  subject to  W (x(t) - x_goal) = 0        (4 equations, 4 unknowns)

with x(t) the end state of the compiled two-dof integrator
(``resarm_drake.arms.fast.two_dof``, friction modes with the coupled sticking
rule) and the exact Jacobian ``dx/dt_i = Phi(T, s_i) f_i`` it propagates
(saltation at every friction event).  W is the scaled metric of eq. 4.28 and
the solver aims two orders inside the goal tolerance.  The thesis minimized
``||x_goal - x(t)|| + 0.1 sum(t)`` instead (eq. 6.9); with as many equations
as unknowns the solutions are isolated points, the time cost only moves the
optimizer off them, and the fastest candidate is chosen across programs.

Speed.  Most of the 32 candidates have no solution.  Before any program is
solved, every candidate is *screened* by a compiled damped Newton iteration
on the same equations (coarser step, friction events placed by interpolation in
the first iterations, a few iterations); a candidate is
handed on only when the screen brings its residual below
``SCREEN_TOLERANCE``, and the screen's point is the starting point of
its refinement (compiled Newton at full accuracy, SNOPT where that does not
converge).  The starting guesses (the pair's time-bound guess, then the
thesis's) are screened one after the other, each later screen capped at the
fastest answer so far plus ``POLISH_MARGIN``: only a faster root is of
use, and a capped screen stalls early on candidates without one.  When
nothing survives, one longer guess (``LONG_GUESS``, 0.6 s in all) is
screened alike, and a call it answers ends there.  When that finds nothing
either, the screen runs again from ``FALLBACK_STARTS`` seeded
random guesses, one after another (shortest first, each after the first answer
capped alike), and when they find nothing too, all 32 programs go to SNOPT
from the thesis guess (``fallback_snopt``, default on: one reachable long pair
in 100 that no screen solves, found in 0.1-0.7 s; a planner, whose connection
attempts mostly have no answer, does without the long guess and both fallbacks:
``resarm_drake.steering.PLANNER_OPTIONS``).
A caller's ``max_duration`` (a planner's budget: only a connection faster
than it is of use) bounds the screen's iterates too, so a candidate that
has no root within it stalls early, on short trajectories.
``screen=False`` solves all 32 programs with SNOPT from the thesis's initial
guess (0.1 s each) and is what the screen is measured against in
``studies/bench_steering_ra2.py``.

Joint limits are checked along every candidate's trajectory (RK4 steps at
most ``h_max`` apart plus every friction event).  With
``limits_in_program=True`` they are also imposed inside the program, as
constraints on the trajectory's joint extrema (the thesis's recommendation,
7.2), so that SNOPT looks for a root that respects them instead of the one
nearest its guess.
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
from numba import njit, prange
from pydrake.solvers import MathematicalProgram, SnoptSolver

from ..arms.fast import simulate_2dof
from ..arms.fast.kernels import with_spring_table
from ..errors import ParameterError, require_number
from .common import SteeringBase, goal_distance, state_scale
from .result import SteerResult, SteerStatus
from .solvers import autodiff_constraint, snopt_options

#: Upper bound of each segment duration in the programs and screens [s].
T_SEGMENT_MAX = 1.0
#: RK4 step of the screen's integration [s].
SCREEN_H = 2e-2
#: Damped Newton iterations of one screen.
SCREEN_ITERATIONS = 25
#: A screened candidate survives when its scaled residual ends below this.
SCREEN_TOLERANCE = 1e-3
#: First screen iterations that place friction events by interpolation (coarse events).
SCREEN_COARSE_ITERATIONS = 8
#: RK4 step of those coarse iterations [s].
SCREEN_H_COARSE = 4e-2
#: Largest Newton step of the screen, per segment duration [s].
SCREEN_MAX_STEP = 0.15
#: Screen abort schedule: after iteration k[i] a residual above r[i] ends the screen.
SCREEN_ABORT = (np.array([3, 6, 9, 12]), np.array([0.9, 0.4, 0.1, 3e-3]))
#: A candidate screened within this of the best answer is still refined [s].
POLISH_MARGIN = 0.01
#: Seeded random guesses of the fallback screen.
FALLBACK_STARTS = 8
#: Slack on a caller's time budget before an answer counts as beyond it [s].
BUDGET_SLACK = 1e-3
#: The thesis's starting guess, per segment [s] (6.3.2).
THESIS_GUESS = 0.1
#: Newton iterations of the compiled refinement at full accuracy.
REFINE_ITERATIONS = 12
#: Largest Newton step of the refinement, per segment duration [s].
REFINE_MAX_STEP = 0.05
_NO_ABORT = (np.zeros(0, dtype=np.int64), np.zeros(0))
#: Whether a screened point on a segment's zero bound that the refinement cannot solve
#: still goes to SNOPT.
SNOPT_FROM_ZERO_BOUND = False
#: A candidate already solved is solved again only from a screen faster by this [s].
SAME_ROOT = 2e-3
#: Second screen guess: the pair's time bound times this, split over the four segments.
BOUND_GUESS_FACTOR = 2.2
#: Range of that guess, per segment [s].
BOUND_GUESS_RANGE = (0.04, 0.6)
#: The long guess screened when the primary guesses find nothing, per segment [s] (0: none).
LONG_GUESS = 0.15
#: The screen's spring torque table: (padding beyond q1's joint range [rad], knot spacing
#: [rad]); 0: the closed form.
SCREEN_SPRING_TABLE = (1.0, 2e-3)


def candidate_sequences(tmax):
    """The 32 torque sequences (4, 2): initial signs x switch sequences, thesis order.

    Returns a list of (signs, switches, torques) with ``signs`` like "+-" and
    ``switches`` like "121".
    """
    out = []
    for s1, s2 in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
        for sw in itertools.product((1, 2), repeat=3):
            signs = np.array([s1, s2], dtype=float)
            rows = [signs.copy()]
            for k in sw:
                signs[k - 1] *= -1.0
                rows.append(signs.copy())
            label = ("+" if s1 > 0 else "-") + ("+" if s2 > 0 else "-")
            out.append((label, "".join(map(str, sw)), np.array(rows) * tmax))
    # thesis order of switch sequences: 111, 112, 121, 211, 122, 212, 221, 222
    order = {s: i for i, s in enumerate(["111", "112", "121", "211", "122", "212", "221", "222"])}
    out.sort(key=lambda c: (["++", "-+", "+-", "--"].index(c[0]), order[c[1]]))
    return out


@njit(cache=True)
def _cap_sum(t, sum_max):
    """Scale durations t down so that their sum is at most ``sum_max`` (in place)."""
    total = 0.0
    for i in range(t.shape[0]):
        total += t[i]
    if total > sum_max:
        f = sum_max / total
        for i in range(t.shape[0]):
            t[i] *= f


@njit(cache=True)
def _finite(rn, grad):
    """Whether a residual norm and its Jacobian are finite."""
    if not math.isfinite(rn):
        return False
    for a in range(grad.shape[0]):
        for b in range(grad.shape[1]):
            if not math.isfinite(grad[a, b]):
                return False
    return True


@njit(cache=True)
def screen_newton(x0, x_goal, torques, t0, P, h, W, t_max, iters, tol, smooth_end,
                  abort_at, abort_ratio, max_step=0.15, sum_max=np.inf, coarse_iterations=0,
                  record=False, h_coarse=0.0):
    """Damped Newton on W (x(t) - x_goal) = 0 with 0 <= t <= t_max (compiled screen).

    Projected Newton steps (least squares when the Jacobian is near
    singular) with a backtracking line search on the residual norm.  Gives
    up when the projected step is not a descent direction of the residual
    norm, when no step of the line search reduces the residual, or when after
    ``abort_at[k]`` iterations the residual is still above ``abort_ratio[k]``
    times its start (``SCREEN_ABORT``).

    ``coarse_iterations``: the first this many iterations simulate with friction
    events placed by interpolation (``simulate_2dof(coarse_events=True)``), the later
    ones exactly: most candidates without a root stop within three iterations, while a
    converging one ends on exact simulations (the screen's setting; the refinement
    uses 0).  ``h_coarse`` (> 0): those iterations also take RK4 steps of up to this
    length instead of ``h`` (``SCREEN_H_COARSE``); at the first exact iteration, or
    when the residual falls below ``tol`` before it, the iterate is simulated again with
    ``h``, so the line search compares residuals of one model and a candidate converges
    on ``h``'s only.

    ``sum_max``: a caller's budget on the total duration.  The iterates are
    kept within it (scaled down when a step would leave it): a root within
    the budget lies inside that set, so the iteration can still reach it,
    while a candidate whose roots all lie beyond it stalls within a few
    iterations, on trajectories no longer than the budget.

    A simulation that is not finite (the arm spun up to hundreds of rad/s, where the
    screen's coarse RK4 steps blow up) ends the candidate at its start with an infinite
    residual, or is a failed trial point of the line search: no root lies there that the
    steering could use, and ``np.linalg.solve`` must not see it.

    ``record``: record the simulations' samples (the refinement: its last simulation is the
    answer's trajectory when the goal is not at rest; the samples cost next to nothing).

    Returns (t, scaled residual norm, iterations used, residual history, the simulation
    at t: a ``TwoDofSimResult``).
    """
    t = t0.copy()
    _cap_sum(t, sum_max)
    hist = np.full(iters + 1, np.nan)
    coarse = coarse_iterations > 0
    # the coarse iterations' step: a longer one (h_coarse) only where it differs from h
    h_c = h_coarse if (coarse and h_coarse > 0.0 and h_coarse != h) else h
    sim = simulate_2dof(x0, torques, t, P, h_c, record, smooth_end, True, coarse)
    at_t = sim
    xf, grad = sim.xf, sim.grad
    r = W * (xf - x_goal)
    rn = math.sqrt(np.sum(r * r))
    if not _finite(rn, grad):
        return t, np.inf, 0, hist, at_t
    r_start = rn
    hist[0] = rn
    it = 0
    while it < iters:
        if rn <= tol and (not coarse or h_c == h):
            break
        stop = False
        for k in range(abort_at.shape[0]):
            if it == abort_at[k] and rn > abort_ratio[k] * r_start:
                stop = True
        if stop:
            break
        if coarse and (it >= coarse_iterations or rn <= tol):
            coarse = False
            if h_c != h:
                # from here on h's model: the iterate's residual and gradient on it (after
                # the abort schedule, which compares the coarse residuals)
                sim = simulate_2dof(x0, torques, t, P, h, record, smooth_end, True, False)
                at_t = sim
                xf, grad = sim.xf, sim.grad
                r = W * (xf - x_goal)
                rn = math.sqrt(np.sum(r * r))
                hist[it] = rn
                if not _finite(rn, grad):
                    rn = np.inf
                    break
                if rn <= tol:
                    break
        Jm = np.empty((4, 4))
        for a in range(4):
            for b in range(4):
                Jm[a, b] = W[a] * grad[a, b]
        JTJ = Jm.T @ Jm
        dt = -np.linalg.solve(JTJ + (1e-10 * (np.trace(JTJ) + 1e-12)) * np.eye(4), Jm.T @ r)
        # a step that the bounds clip is not always a descent direction of the residual
        # norm: where its first-order change (r . J d, d the step without the components
        # that push a duration through its bound) is not negative no short step along it
        # helps, and the line search would spend its three simulations for nothing
        slope = 0.0
        for a in range(4):
            jd = 0.0
            for b in range(4):
                if not ((t[b] <= 0.0 and dt[b] < 0.0) or (t[b] >= t_max and dt[b] > 0.0)):
                    jd += Jm[a, b] * dt[b]
            slope += r[a] * jd
        if slope >= 0.0:
            break
        # trust region: no duration moves by more than max_step in one iteration (a far
        # Newton step would simulate seconds of motion only to be cut back)
        big = np.max(np.abs(dt))
        lam = 1.0 if big <= max_step else max_step / big
        accepted = False
        for _ls in range(3):
            tn = np.minimum(np.maximum(t + lam * dt, 0.0), t_max)
            _cap_sum(tn, sum_max)
            sim = simulate_2dof(x0, torques, tn, P, h_c if coarse else h, record, smooth_end,
                                True, coarse)
            xn, gn = sim.xf, sim.grad
            rr = W * (xn - x_goal)
            rnn = math.sqrt(np.sum(rr * rr))
            if rnn < rn and _finite(rnn, gn):
                t, xf, grad, r, rn, at_t = tn, xn, gn, rr, rnn, sim
                accepted = True
                break
            lam *= 0.5
        it += 1
        hist[it] = rn
        if not accepted:
            break
    return t, rn, it, hist, at_t


@njit(cache=True, parallel=True)
def screen_pairs(X0, XG, cand_torques, guesses, n_guesses, P, h, W, t_max, iters, tol,
                 smooth_end, abort_at, abort_ratio, max_step, sum_max, coarse_iterations=0,
                 h_coarse=0.0):
    """``screen_newton`` for every pair, candidate and guess (its first
    ``coarse_iterations`` with friction events placed by interpolation and RK4 steps of up
    to ``h_coarse`` where that is > 0): the pairs' candidates spread over the cores (one
    call screens k pairs x 32 candidates).

    X0, XG (k, 4): the pairs; guesses (k, g, 4) with the first ``n_guesses[p]`` used for
    pair p; smooth_end (k,) and sum_max (k,) per pair.  Each (pair, candidate, guess) is
    the same computation whether it is screened alone or in a batch.

    Returns (t (k, n_cand, g, 4), residual norms (k, n_cand, g), inf where unused).
    """
    k, nc, ng = X0.shape[0], cand_torques.shape[0], guesses.shape[1]
    T = np.zeros((k, nc, ng, 4))
    R = np.full((k, nc, ng), np.inf)
    for idx in prange(k * nc):
        p = idx // nc
        c = idx - p * nc
        for g in range(n_guesses[p]):
            tv, rn, _it, _h, _s = screen_newton(X0[p], XG[p], cand_torques[c], guesses[p, g],
                                                P, h, W, t_max, iters, tol, smooth_end[p],
                                                abort_at, abort_ratio, max_step, sum_max[p],
                                                coarse_iterations, False, h_coarse)
            T[p, c, g] = tv
            R[p, c, g] = rn
    return T, R


class BangBang2Steering(SteeringBase):
    """32-candidate three-switch bang-bang steering for ``ra2``, SNOPT through Drake."""

    name = "bang-bang"
    accepts_budget = True

    def __init__(self, arm, screen: bool = True, multistart: int = 0, seed: int = 0,
                 limits_in_program: bool = False, enforce_limits: bool = True,
                 max_iterations: int = 100, feasibility_tolerance: float = 1e-9,
                 all_optima: bool = False, polish_margin: float = POLISH_MARGIN,
                 fallback_starts: int = FALLBACK_STARTS, fallback_snopt: bool = True,
                 newton: bool = True, bound_guess: bool = True,
                 long_guess: float = LONG_GUESS, **kw):
        super().__init__(arm, **kw)
        if arm.ndof != 2:
            raise ParameterError("the three-switch steering is for the two-dof arm")
        self.tmax = np.asarray(arm.torque_limits, dtype=float)
        self.scale = state_scale(2)
        self.screen = bool(screen)
        # fixed, seeded guesses: the same call gives the same answer whatever came before
        rng = np.random.default_rng(seed)
        self._multistart_guesses = [rng.uniform(0.0, 0.4, 4) for _ in range(int(multistart))]
        self._fallback_guesses = [rng.uniform(0.0, 0.4, 4) for _ in range(int(fallback_starts))]
        # the fallback guesses screened one at a time, shortest first, each after the first
        # answer capped at it (False: all in one screen, as before; the tests compare both)
        self._fallback_sequential = True
        self._fallback_shortest_first = sorted(self._fallback_guesses,
                                               key=lambda g: float(np.sum(g)))
        self.fallback_snopt = bool(fallback_snopt)
        self._snopt_from_zero_bound = SNOPT_FROM_ZERO_BOUND  # the tests compare both
        self.limits_in_program = bool(limits_in_program)
        self.enforce_limits = bool(enforce_limits)
        self.all_optima = bool(all_optima)
        self.polish_margin = float(polish_margin)
        self.newton = bool(newton) and not self.limits_in_program
        self.bound_guess = bool(bound_guess)
        self.long_guess = require_number("long_guess [s per segment]", long_guess, 0.0,
                                         T_SEGMENT_MAX)
        self.feasibility_tolerance = float(feasibility_tolerance)
        self.solver = SnoptSolver()
        if not self.solver.available() or not self.solver.enabled():
            raise ParameterError("SNOPT is not available in this Drake build")
        self.options = snopt_options(feasibility_tolerance, 1e-8, max_iterations)
        self.candidates = distinct_candidates(candidate_sequences(self.tmax))
        self._cand_torques = np.ascontiguousarray(np.array([c[2] for c in self.candidates]))
        # the screen's spring is tabulated (SCREEN_SPRING_TABLE); refinement and checks use
        # the closed form
        pad, spacing = SCREEN_SPRING_TABLE
        lo, hi = float(arm.joint_lower[0]), float(arm.joint_upper[0])
        self._P_screen = (with_spring_table(self.fast.P, lo - pad, hi + pad, spacing)
                          if spacing > 0 else self.fast.P)
        self._problem = {}
        self._programs = [self._build_program(i) for i in range(len(self.candidates))]
        self._prescreened = {}  # screens made by prescreen(), by their exact inputs
        self.prescreen_hits = 0

    # ---------------------------------------------------------------- programs
    def _build_program(self, index):
        prog = MathematicalProgram()
        t = prog.NewContinuousVariables(4, "t")
        prog.AddBoundingBoxConstraint(0.0, T_SEGMENT_MAX, t)
        prog.AddConstraint(lambda tt, i=index: self._goal_residual(i, tt),
                           np.zeros(4), np.zeros(4), t, description="reach goal")
        if self.limits_in_program:
            lo = np.concatenate([self.arm.joint_lower, np.full(2, -np.inf)])
            hi = np.concatenate([np.full(2, np.inf), self.arm.joint_upper])
            prog.AddConstraint(lambda tt, i=index: self._extrema(i, tt), lo, hi, t,
                               description="joint limits along the path")
        return prog, t

    def _sim(self, index, tv, smooth):
        p = self._problem
        return simulate_2dof(p["x_from"], self.candidates[index][2], tv, self.fast.P, self.h_max,
                             False, smooth, True)

    def _goal_residual(self, index, t):
        p = self._problem

        def evaluate(tv):
            sim = self._sim(index, tv, p["to_rest"])
            return self.scale * (sim.xf - p["x_to"]), self.scale[:, None] * sim.grad
        return autodiff_constraint(t, evaluate, 0.0, T_SEGMENT_MAX)

    def _extrema(self, index, t):
        p = self._problem

        def evaluate(tv):
            sim = self._sim(index, tv, p["to_rest"])
            return np.concatenate([sim.qmin, sim.qmax]), sim.ext_grad
        return autodiff_constraint(t, evaluate, 0.0, T_SEGMENT_MAX)

    # ----------------------------------------------------------------- guesses
    def guesses(self, x_from=None, x_to=None, max_duration=None):
        """Starting durations: with the pair and no budget, first a quarter of
        ``BOUND_GUESS_FACTOR`` times its time bound each (``time_lower_bound``);
        the thesis's 0.1 s each; then the seeded multi-starts.  Within a caller's budget,
        each is scaled down to fit it, and guesses that coincide are screened once.
        """
        out = [np.full(4, THESIS_GUESS)]
        # within a budget the thesis guess is scaled to fit it, which is most of what the
        # bound's guess adds: it is used for calls without a budget only
        if x_from is not None and self.bound_guess and max_duration is None:
            lb = float(self.time_lower_bound(x_from, np.atleast_2d(x_to))[0])
            out.insert(0, np.full(4, float(np.clip(BOUND_GUESS_FACTOR * lb, *BOUND_GUESS_RANGE))
                                  / 4.0))
        out += list(self._multistart_guesses)
        if max_duration is not None:
            out = [_within_budget(g, max_duration) for g in out]
        unique = []
        for g in out:
            if not any(_coincide(g, u) for u in unique):
                unique.append(g)
        return unique

    def _long_guesses(self, primary, max_duration=None):
        """The long guess (``LONG_GUESS``) as a list of at most one: scaled to fit a
        caller's budget as the primary guesses are, and none where it is off or coincides
        with a primary guess (the bound's guess at the top of its range)."""
        if self.long_guess <= 0.0:
            return []
        g = np.full(4, self.long_guess)
        if max_duration is not None:
            g = _within_budget(g, max_duration)
        return [] if any(_coincide(g, u) for u in primary) else [g]

    def _screen(self, x_from, x_to, guesses, max_duration=None, coarse_iterations=None):
        """Screened starts [(candidate index, durations)], at most one per candidate.

        With ``max_duration`` the screen's iterates stay within it (plus
        ``BUDGET_SLACK``): only roots within the caller's budget are sought.
        A screen made beforehand by ``prescreen`` for exactly these inputs is used
        instead of screening again.
        """
        cap = _budget_cap(max_duration)
        key = _screen_key(x_from, x_to, guesses, cap)
        if key in self._prescreened:
            self.prescreen_hits += 1
            return self._prescreened.pop(key)
        return self._screen_many([x_from], [x_to], [guesses], [cap], coarse_iterations)[0]

    def _screen_many(self, X_from, X_to, guesses, caps, coarse_iterations=None):
        """``_screen`` of several pairs in one compiled call (``screen_pairs``);
        ``coarse_iterations`` defaults to ``SCREEN_COARSE_ITERATIONS``."""
        T, R = self._screen_points(X_from, X_to, guesses, caps, coarse_iterations)
        # per pair and candidate, the shortest of the guesses' points that converged (the
        # first of equal ones)
        ok = R <= SCREEN_TOLERANCE
        best = np.argmin(np.where(ok, T.sum(axis=3), np.inf), axis=2)
        has = ok.any(axis=2)
        return [[(int(c), T[p, c, best[p, c]].copy()) for c in np.flatnonzero(has[p])]
                for p in range(len(X_from))]

    def _screen_points(self, X_from, X_to, guesses, caps, coarse_iterations=None):
        """The screen's end points of several pairs (``screen_pairs``' durations (k, 32,
        g, 4) and scaled residuals (k, 32, g), inf where a pair has fewer guesses), whether
        they converged or not; ``_screen_many`` keeps those that did."""
        if coarse_iterations is None:
            coarse_iterations = SCREEN_COARSE_ITERATIONS
        k = len(X_from)
        ng = max(len(g) for g in guesses)
        G = np.zeros((k, ng, 4))
        n_g = np.zeros(k, dtype=np.int64)
        for p, g in enumerate(guesses):
            G[p, :len(g)] = np.asarray(g, dtype=float)
            n_g[p] = len(g)
        X0 = np.ascontiguousarray(np.array(X_from, dtype=float).reshape(k, 4))
        XG = np.ascontiguousarray(np.array(X_to, dtype=float).reshape(k, 4))
        to_rest = np.array([bool(np.all(x[2:] == 0.0)) for x in XG])
        T, R = screen_pairs(X0, XG, self._cand_torques, G, n_g, self._P_screen, SCREEN_H,
                            self.scale, T_SEGMENT_MAX, SCREEN_ITERATIONS,
                            SCREEN_TOLERANCE * 1e-2, to_rest, SCREEN_ABORT[0], SCREEN_ABORT[1],
                            SCREEN_MAX_STEP, np.array(caps, dtype=float), int(coarse_iterations),
                            SCREEN_H_COARSE)
        return T, R

    def prescreen(self, x_from, X_to, max_durations=None):
        """Screen the first stage of several calls from ``x_from`` (or from each row of it)
        to the rows of ``X_to`` in one compiled call, over both cores.

        A later call with exactly these inputs (states and budget, bit for bit) uses the
        stored screen instead of screening again, so its answer is the one it would have
        given alone; a call whose inputs changed in between screens afresh.
        ``clear_prescreen`` drops what was not used.  Returns the number of pairs
        screened.
        """
        X_to = np.atleast_2d(np.asarray(X_to, dtype=float))
        k = len(X_to)
        if not self.screen or k == 0:
            return 0
        X_from = np.broadcast_to(np.asarray(x_from, dtype=float), (k, 4))
        if max_durations is None:
            max_durations = [None] * k
        keys, froms, tos, gs, caps = [], [], [], [], []
        for a, b, m in zip(X_from, X_to, max_durations):
            a, b = self._checked_pair(a, b)  # as the call itself will see them
            m = None if m is None else float(m)
            g = self.guesses(a, b, m)[:1]  # the call's first screen
            keys.append(_screen_key(a, b, g, _budget_cap(m)))
            froms.append(a)
            tos.append(b)
            gs.append(g)
            caps.append(_budget_cap(m))
        for key, starts in zip(keys, self._screen_many(froms, tos, gs, caps)):
            self._prescreened[key] = starts
        return k

    def clear_prescreen(self):
        """Drop the screens of ``prescreen`` that no call used."""
        self._prescreened.clear()

    def _refine(self, index, guess):
        """The screened point refined by compiled Newton on the program's own equations (the
        integrator at ``h_max``, the same smoothing); (durations, converged, simulation).

        The simulation is the recorded one at the durations when the refinement converged
        to a goal that is not at rest (without end smoothing it is the very simulation the
        answer's check would make), else None.
        """
        p = self._problem
        record = not p["to_rest"]
        tv, rn, _it, _h, sim = screen_newton(
            p["x_from"], p["x_to"], self._cand_torques[index], np.asarray(guess, dtype=float),
            self.fast.P, self.h_max, self.scale, T_SEGMENT_MAX, REFINE_ITERATIONS,
            self.feasibility_tolerance, p["to_rest"], _NO_ABORT[0], _NO_ABORT[1],
            REFINE_MAX_STEP, np.inf, 0, record)
        converged = bool(rn <= self.feasibility_tolerance)
        return tv, converged, (sim if converged and record else None)

    def _solve(self, starts, x_from, x_to, tried, found):
        """Solve the candidates of ``starts``, fastest screened first; append to tried / found.

        With ``newton`` (the default) a screened candidate is first refined by
        compiled Newton (``_refine``); its SNOPT program is solved only
        when that does not converge, or always with ``newton=False`` (the
        thesis's programs; ``studies/bench_steering_kinds.py`` compares both).
        """
        starts = sorted(starts, key=lambda s: float(np.sum(s[1])))
        solved = self._problem.setdefault("solved", {})
        for index, guess in starts:
            if (found and not self.all_optima
                    and float(np.sum(guess)) > found[0][0] + self.polish_margin):
                break  # sorted by screened duration: the rest cannot win
            if index in solved and float(np.sum(guess)) > solved[index] - SAME_ROOT:
                continue  # this candidate's root from an earlier screen, or a slower one
            converged, sim = False, None
            refined = self.newton and self.screen
            if refined:
                tv, converged, sim = self._refine(index, guess)
                status = "compiled Newton"
            if not converged:
                if refined and not self._snopt_from_zero_bound and not np.all(guess > 0.0):
                    # a screened point on a segment's zero bound that the refinement cannot
                    # solve is not handed to SNOPT (SNOPT_FROM_ZERO_BOUND)
                    status = "compiled Newton: no root (screened point on a zero bound)"
                else:
                    prog, t = self._programs[index]
                    res = self.solver.Solve(prog, guess, self.options)
                    tv = np.clip(res.GetSolution(t), 0.0, T_SEGMENT_MAX)
                    status = str(res.get_solution_result())
            if sim is None:
                # recorded (at no extra cost): the answer's trajectory if it wins (make_result)
                sim = simulate_2dof(x_from, self.candidates[index][2], tv, self.fast.P,
                                    self.h_max, True, False, False)
            err = goal_distance(sim.xf, x_to)
            reached = err <= self.goal_tolerance
            # the joint limits, and the velocity limits (the motors' top speeds) on the
            # recorded samples
            within_joints = bool(self.limits_ok(sim.qmin, sim.qmax))
            within = within_joints and bool(self.arm.within_velocity_limits(sim.states))
            label, sw, _tq = self.candidates[index]
            cand = {"signs": label, "switches": sw, "durations": tv.tolist(),
                    "screened_duration": float(np.sum(guess)),
                    "duration": float(tv.sum()), "goal_error": err, "reached": reached,
                    "within_limits": within, "within_joint_limits": within_joints,
                    "solver_status": status}
            tried.append(cand)
            solved[index] = min(solved.get(index, np.inf), float(tv.sum()))
            if reached and (within or not self.enforce_limits):
                found.append((float(tv.sum()), index, tv, cand, sim))
                found.sort(key=lambda f: f[0])

    # ------------------------------------------------------------------- steer
    def _steer(self, x_from, x_to, max_duration=None):
        t0 = time.perf_counter()
        to_rest = bool(np.all(x_to[2:] == 0.0))
        self._problem = {"x_from": x_from, "x_to": x_to, "to_rest": to_rest}
        tried, found, stages, n_programs = [], [], [], 0
        t_screen = 0.0
        # stages (kind, guesses, role): the primary guesses are screened one after
        # another, each later screen capped at the fastest answer found so far (only a
        # faster root is of use, and a capped screen stalls early on the others); the long
        # guess only when they found nothing; the fallback stages only when it found
        # nothing either, the fallback guesses one after another too (shortest first, each
        # later one capped alike), and the last stage only when they found nothing either
        if not self.screen:
            plan = [("snopt", self.guesses()[:1] + list(self._multistart_guesses), "primary")]
        else:
            primary = self.guesses(x_from, x_to, max_duration)
            plan = [("screen", [g], "primary") for g in primary]
            plan += [("screen", [g], "long") for g in self._long_guesses(primary, max_duration)]
            if self._fallback_sequential:
                plan += [("screen", [g], "fallback") for g in self._fallback_shortest_first]
            elif self._fallback_guesses:
                plan.append(("screen", self._fallback_guesses, "fallback"))
            if self.fallback_snopt:
                plan.append(("snopt", [np.full(4, THESIS_GUESS)], "last"))
        beyond = 0
        previous = "primary"
        for kind, guesses, role in plan:
            # entering the long guess, the fallback or the last stage: only for calls that
            # found nothing, not even too slow roots, nor roots above the top speeds (later
            # stages' roots are slower ones; the optimum under the top speeds holds them:
            # ``optimal_motion.within_top_speeds``); later fallback guesses run on, capped
            # at what they found
            if role != previous and ((found and not self.all_optima) or (
                    not found and (beyond or _over_top_speeds(tried)))):
                break
            previous = role
            budget = max_duration
            if found and not self.all_optima:
                # a root screened within the polish margin of the best may still solve faster
                best = found[0][0] + self.polish_margin
                budget = best if budget is None else min(budget, best)
            ts = time.perf_counter()
            if kind == "screen":
                # the fallback screen, for the hard pairs, simulates exactly throughout
                starts = self._screen(x_from, x_to, guesses, budget,
                                      0 if role == "fallback" else SCREEN_COARSE_ITERATIONS)
            else:
                starts = [(i, g) for i in range(len(self.candidates)) for g in guesses]
            t_screen += time.perf_counter() - ts
            stages.append(f"{role if role in ('fallback', 'long') else kind}x{len(guesses)}")
            if budget is not None and kind == "screen":
                # the screen's durations are within ~1e-6 s of the solved ones (measured): a
                # candidate screened longer than the budget cannot be of use
                keep = [st for st in starts if float(np.sum(st[1])) <= budget + BUDGET_SLACK]
                beyond += len(starts) - len(keep)
                starts = keep
            n_programs += len(starts)
            self._solve(starts, x_from, x_to, tried, found)
        if not found and beyond and max_duration is not None:
            wall = time.perf_counter() - t0
            return SteerResult.failure(SteerStatus.NO_SOLUTION, x_from, x_to,
                                       steering=self.name, beyond_budget=True,
                                       wall_s=wall, screen_s=t_screen, stages=stages)
        wall = time.perf_counter() - t0
        info = {"steering": self.name, "solver": "snopt", "candidates": tried, "wall_s": wall,
                "screen_s": t_screen, "programs_solved": n_programs, "screen": self.screen,
                "stages": stages}
        if not found:
            n_reached = sum(1 for c in tried if c["reached"])
            status = SteerStatus.NO_SOLUTION if (n_reached or self.screen) \
                else SteerStatus.SOLVER_FAILURE
            return SteerResult.failure(status, x_from, x_to, **info)
        _, index, tv, cand, sim = found[0]
        info.update(signs=cand["signs"], switches=cand["switches"],
                    local_optima=[f[3] for f in _distinct(found)])
        return self.make_result(x_from, x_to, self.candidates[index][2], tv, info, sim=sim)

    def candidate_result(self, x_from, x_to, cand) -> SteerResult:
        """The trajectory of one entry of ``info["local_optima"]`` (or ``"candidates"``)."""
        index = next(i for i, c in enumerate(self.candidates)
                     if (c[0], c[1]) == (cand["signs"], cand["switches"]))
        return self.make_result(np.asarray(x_from, dtype=float), np.asarray(x_to, dtype=float),
                                self.candidates[index][2], np.array(cand["durations"]), dict(cand))


def distinct_candidates(candidates) -> list:
    """The candidates whose torque sequences differ (the first of each): with a passive
    joint (its torque zero) the switches of its motor change nothing, and the 32 sequences
    are 16 (8 of them with a switch that changes nothing)."""
    out, seen = [], set()
    for cand in candidates:
        key = (np.asarray(cand[2], dtype=float) + 0.0).tobytes()  # -0.0 is 0.0
        if key not in seen:
            seen.add(key)
            out.append(cand)
    return out


def above_top_speeds(cand) -> bool:
    """Whether a solved candidate (an entry of ``info["candidates"]``) reached the goal
    within the joint limits but above a top speed."""
    return bool(cand.get("reached") and cand.get("within_joint_limits")
                and not cand.get("within_limits"))


def _over_top_speeds(tried) -> bool:
    """Whether a candidate of ``tried`` is ``above_top_speeds``."""
    return any(above_top_speeds(c) for c in tried)


def _budget_cap(max_duration):
    """The screen's cap on the total duration for a caller's budget (inf without one)."""
    return np.inf if max_duration is None else float(max_duration) + BUDGET_SLACK


def _within_budget(g, max_duration):
    """Guess g scaled down so that its total fits a caller's budget (``_budget_cap``)."""
    return g * min(1.0, _budget_cap(max_duration) / g.sum()) if g.sum() > 0 else g


def _screen_key(x_from, x_to, guesses, cap):
    """The exact inputs of one screen, as a dictionary key."""
    return (np.asarray(x_from, dtype=float).tobytes(), np.asarray(x_to, dtype=float).tobytes(),
            np.asarray(guesses, dtype=float).tobytes(), float(cap))


def _coincide(g, u):
    """Whether guess g is guess u for the screen: ``np.allclose(g, u, rtol=0.1, atol=1e-3)``
    without its overhead."""
    return bool(np.all(np.abs(g - u) <= 1e-3 + 0.1 * np.abs(u)))


def _distinct(found, tol=1e-6):
    """Successful candidates with distinct trajectories (same duration and end = same optimum)."""
    out = []
    for f in found:
        if not any(abs(f[0] - g[0]) < tol * max(1.0, f[0]) for g in out):
            out.append(f)
    return out


__all__ = ["T_SEGMENT_MAX", "BangBang2Steering", "above_top_speeds", "candidate_sequences",
           "distinct_candidates", "screen_newton", "screen_pairs"]
