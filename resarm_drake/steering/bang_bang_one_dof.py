"""Numerical bang-bang steering as Drake MathematicalPrograms (thesis 5.5, 6.3).

For each candidate switching structure (a fixed sequence of torque vectors,
each component at +-Tmax) one MathematicalProgram is solved over the
segment durations t >= 0:

    minimize    sum(t)
    subject to  W (x(t) - x_goal) = 0,

where x(t) is the end state of the compiled integrator
(``resarm_drake.arms.fast``) and W the scaled metric of eq. 4.28.  The
constraint's Jacobian is exact: the integrator propagates the
state-transition matrix, with saltation where friction switches, so
``dx/dt_i = Phi(T, s_i) f_i(x(s_i))``.  The thesis instead penalized the goal
distance in the cost (eq. 5.28); with the goal as a constraint the program
reaches it to the solver's feasibility tolerance, far inside
``GOAL_TOLERANCE``.

For one dof the candidates are the two one-switch sequences (+-, -+), the
structure Pontryagin's principle gives (thesis 5.3).  Initial guesses come
from the approximate analytic steering (constant spring and friction
torque), so that SNOPT starts near the root.  Every candidate's trajectory is
checked against the joint limits and the fastest feasible one wins.

Where neither one-switch sequence reaches the goal within the limits (a spring so stiff
that one push cannot carry the arm over its barrier), the steering first looks for a
proof that nothing can (``braking_certificate``:
status INFEASIBLE with ``info["certificate"]``), then solves multi-switch structures from
the crossings of pumping chains (``info["multi_switch"]``), and otherwise answers
NO_SOLUTION with what it tried.
"""

from __future__ import annotations

import time

import math

import numpy as np
from numba import njit
from pydrake.solvers import IpoptSolver, MathematicalProgram, SnoptSolver, SolverOptions

from ..errors import ParameterError
from ..arms.fast import simulate_1dof
from .analytic import SEQUENCES_1DOF
from .common import SteeringBase, goal_distance, state_scale
from .phase_plane import (braking_certificate, chain_guesses, merged_arcs,
                          monotone_speed_profile, polyline_crossings, profile_arcs,
                          profile_duration, pumping_chain)
from .result import SteerResult, SteerStatus
from .solvers import autodiff_constraint, snopt_options

#: Longest segment a program may choose [s]; the one-dof arm crosses its whole
#: range in about 0.4 s.
T_SEGMENT_MAX = 2.0
#: How far beyond the joint limits the guess curves are traced [rad].
GUESS_MARGIN = 0.05
#: A sequence whose switch-point guess is slower than the best solved one by more than
#: this is not solved [s] (the guesses are within about 1e-5 s of the solutions).
SKIP_MARGIN = 1e-3
#: Compiled Newton refinement of a guess before (instead of) SNOPT: iterations.
NEWTON_ITERATIONS = 10
#: Where no one-switch motion exists: arcs per pumping chain (from the start and back from
#: the goal), the multi-switch guesses solved, and SNOPT's major iterations on each.
PUMP_ARCS = 12
PUMP_GUESSES = 6
PUMP_ITERATIONS = 200
#: The projected descent of a multi-switch structure: steps, and the first step's length
#: along the projected gradient (whose entries are of order one) [s].
DESCENT_ITERATIONS = 100
DESCENT_STEP = 0.01
#: Under a speed limit the hold runs this far below it [rad/s] (the speed between the
#: re-simulation's 1 ms samples rises less than 3e-4 rad/s above them on ra1; the larger
#: margins where the motion rises above the top speed), in segments of this length [s],
#: each torque found by this many bisections.
HOLD_MARGINS = (1e-3, 4e-3, 1.6e-2, 6.4e-2)
HOLD_STEP = 1e-3
HOLD_BISECTIONS = 40


@njit(cache=True)
def newton_1dof(x0, x_goal, torques, t0, P, h, W, t_max, iters, tol, smooth_end):
    """Damped Newton on W (x(t) - x_goal) = 0 over the one-dof segment durations.

    The same equations as the program (compiled integrator at step ``h``,
    exact duration gradients), from a switch-point guess that is already
    within about 1e-5 s: it converges in two or three iterations.  Returns
    (t, scaled residual norm).
    """
    t = t0.copy()
    sim = simulate_1dof(x0, torques, t, P, h, False, smooth_end)
    xf, grad = sim.xf, sim.grad
    r0, r1 = W[0] * (xf[0] - x_goal[0]), W[1] * (xf[1] - x_goal[1])
    rn = math.sqrt(r0 * r0 + r1 * r1)
    m = t.shape[0]
    for _it in range(iters):
        if rn <= tol:
            break
        # least-squares step on the 2 x m Jacobian (m = 2: the Newton step)
        JTJ = np.zeros((m, m))
        JTr = np.zeros(m)
        for a in range(m):
            ja0, ja1 = W[0] * grad[0, a], W[1] * grad[1, a]
            JTr[a] = ja0 * r0 + ja1 * r1
            for b in range(m):
                JTJ[a, b] = ja0 * W[0] * grad[0, b] + ja1 * W[1] * grad[1, b]
        reg = 1e-14 * (np.trace(JTJ) + 1e-12)
        for a in range(m):
            JTJ[a, a] += reg
        dt = -np.linalg.solve(JTJ, JTr)
        lam = 1.0
        accepted = False
        for _ls in range(4):
            tn = np.minimum(np.maximum(t + lam * dt, 0.0), t_max)
            sim = simulate_1dof(x0, torques, tn, P, h, False, smooth_end)
            xn, gn = sim.xf, sim.grad
            q0, q1 = W[0] * (xn[0] - x_goal[0]), W[1] * (xn[1] - x_goal[1])
            rnn = math.sqrt(q0 * q0 + q1 * q1)
            if rnn < rn:
                t, grad, r0, r1, rn = tn, gn, q0, q1, rnn
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            break
    return t, rn


def curve_crossings_numpy(t1s, x1s, t2s, x2s, direction):
    """Crossings of two sampled curves that are monotone in omega.

    Curve 1 (forward from the start) moves in omega with sign ``direction``;
    curve 2 (backward from the goal) with the same sign.  Returns a list of
    (t1, t2): the time along each curve at every crossing, by linear
    interpolation on the samples.  The reference that ``curve_crossings`` (compiled,
    the same bits) is tested against.
    """
    w1, w2 = direction * x1s[:, 1], direction * x2s[:, 1]
    if w1.size < 2 or w2.size < 2:
        if w1.size == 1 and w2.size >= 1:  # the start cannot move: only t1 = 0
            w1 = np.array([w1[0], w1[0]])
        else:
            return []
    if np.any(np.diff(w1) < 0) or np.any(np.diff(w2) < 0):
        return []  # not monotone: no guess from this construction
    lo, hi = max(w1[0], w2[0]), min(w1[-1], w2[-1])
    if lo > hi:
        return []
    grid = np.unique(np.concatenate([w1[(w1 >= lo) & (w1 <= hi)], w2[(w2 >= lo) & (w2 <= hi)],
                                     [lo, hi]]))
    if grid.size < 2:
        grid = np.array([lo, lo])
    gap = np.interp(grid, w1, x1s[:, 0]) - np.interp(grid, w2, x2s[:, 0])
    out = []
    for i in range(grid.size - 1):
        g0, g1 = gap[i], gap[i + 1]
        if g0 == 0.0 or g0 * g1 < 0.0 or (i == grid.size - 2 and g1 == 0.0):
            w = grid[i] if g0 == 0.0 else (grid[i + 1] if g1 == 0.0 and g0 != 0.0 and g0 * g1 >= 0
                                             else grid[i] - g0 * (grid[i + 1] - grid[i]) / (g1 - g0))
            out.append((float(np.interp(w, w1, t1s)), float(np.interp(w, w2, t2s))))
    # a crossing right at the ends of the common range (t1 = 0 or t2 = 0) within sampling error
    if not out and grid.size >= 2:
        k = int(np.argmin(np.abs(gap)))
        if abs(gap[k]) < 1e-3:
            out.append((float(np.interp(grid[k], w1, t1s)), float(np.interp(grid[k], w2, t2s))))
    return out


@njit(cache=True)
def _crossings(t1s, w1, th1, t2s, w2, th2):
    """``curve_crossings_numpy`` from its monotonicity check on (both curves with at
    least two samples), compiled: the same operations in the same order.  Returns (n, 2)."""
    out = np.empty((0, 2))
    for i in range(w1.size - 1):
        if w1[i + 1] - w1[i] < 0:
            return out
    for i in range(w2.size - 1):
        if w2[i + 1] - w2[i] < 0:
            return out
    lo, hi = max(w1[0], w2[0]), min(w1[-1], w2[-1])
    if lo > hi:
        return out
    grid = np.unique(np.concatenate((w1[(w1 >= lo) & (w1 <= hi)], w2[(w2 >= lo) & (w2 <= hi)],
                                     np.array([lo, hi]))))
    if grid.size < 2:
        grid = np.array([lo, lo])
    gap = np.interp(grid, w1, th1) - np.interp(grid, w2, th2)
    rows = []
    for i in range(grid.size - 1):
        g0, g1 = gap[i], gap[i + 1]
        if g0 == 0.0 or g0 * g1 < 0.0 or (i == grid.size - 2 and g1 == 0.0):
            if g0 == 0.0:
                w = grid[i]
            elif g1 == 0.0 and g0 != 0.0 and g0 * g1 >= 0:
                w = grid[i + 1]
            else:
                w = grid[i] - g0 * (grid[i + 1] - grid[i]) / (g1 - g0)
            rows.append((np.interp(w, w1, t1s), np.interp(w, w2, t2s)))
    if len(rows) == 0 and grid.size >= 2:
        k = np.argmin(np.abs(gap))
        if abs(gap[k]) < 1e-3:
            rows.append((np.interp(grid[k], w1, t1s), np.interp(grid[k], w2, t2s)))
    out = np.empty((len(rows), 2))
    for i in range(len(rows)):
        out[i, 0], out[i, 1] = rows[i]
    return out


def curve_crossings(t1s, x1s, t2s, x2s, direction):
    """Crossings of two sampled curves that are monotone in omega.

    Curve 1 (forward from the start) moves in omega with sign ``direction``;
    curve 2 (backward from the goal) with the same sign.  Returns a list of
    (t1, t2): the time along each curve at every crossing, by linear
    interpolation on the samples.  Compiled (``_crossings``); the numpy code it replaced
    (``curve_crossings_numpy``, about half of a ra1 steering call) gives the same bits.
    """
    w1, w2 = direction * x1s[:, 1], direction * x2s[:, 1]
    if w1.size < 2 or w2.size < 2:  # the rare short curves: the reference itself
        return curve_crossings_numpy(t1s, x1s, t2s, x2s, direction)
    out = _crossings(np.ascontiguousarray(t1s, dtype=float), np.ascontiguousarray(w1),
                     np.ascontiguousarray(x1s[:, 0]), np.ascontiguousarray(t2s, dtype=float),
                     np.ascontiguousarray(w2), np.ascontiguousarray(x2s[:, 0]))
    return [(float(a), float(b)) for a, b in out]


class BangBangSteering(SteeringBase):
    """Time-optimal bang-bang steering solved by SNOPT (or IPOPT) through Drake."""

    name = "bang-bang"

    def __init__(self, arm, solver: str = "snopt", max_iterations: int = 60,
                 feasibility_tolerance: float = 1e-10, time_cost: bool = False,
                 newton: bool = True, **kw):
        super().__init__(arm, **kw)
        self.time_cost = time_cost
        self.newton = bool(newton) and not time_cost
        self.feasibility_tolerance = float(feasibility_tolerance)
        if arm.ndof != 1:
            raise ParameterError("bang-bang steering for the two-dof arm is not built yet")
        self.tmax = np.asarray(arm.torque_limits, dtype=float)
        self.inertia = float(arm.mass_matrix([0.0])[0, 0])
        self.scale = state_scale(arm.ndof)
        if solver == "snopt":
            self.solver = SnoptSolver()
            # snopt_options sets "Nonderivative linesearch": with the derivative line search
            # SNOPT rejected full Newton steps that cut the goal residual from 1e-6 to 1e-11
            # and stalled ("cannot be improved", info 41) on 6 of 1000 random ra1 pairs; the
            # nonderivative line search takes them
            self.options = snopt_options(feasibility_tolerance, 1e-8, max_iterations)
        elif solver == "ipopt":
            self.solver = IpoptSolver()
            self.options = SolverOptions()
            sid = self.solver.solver_id()
            self.options.SetOption(sid, "tol", feasibility_tolerance)
            self.options.SetOption(sid, "constr_viol_tol", feasibility_tolerance)
            self.options.SetOption(sid, "max_iter", 5 * max_iterations)
            self.options.SetOption(sid, "print_level", 0)
        else:
            raise ParameterError(f"unknown solver {solver!r}; choose 'snopt' or 'ipopt'")
        if not self.solver.available() or not self.solver.enabled():
            raise ParameterError(f"solver {solver} is not available in this Drake build")
        self.solver_name = solver
        self.sequences = [np.array([[s1], [s2]]) * self.tmax for s1, s2 in SEQUENCES_1DOF]
        self._problem = {}  # x_from, x_to, torques of the program being solved
        self._programs = [self._build_program(i, seq) for i, seq in enumerate(self.sequences)]
        self._multi_programs = {}  # signs -> (program, durations, torques), built when needed
        self._multi_options = snopt_options(feasibility_tolerance, 1e-8, PUMP_ITERATIONS) \
            if solver == "snopt" else self.options

    # ---------------------------------------------------------------- programs
    def _build_program(self, index, torques):
        prog = MathematicalProgram()
        t = prog.NewContinuousVariables(torques.shape[0], "t")
        prog.AddBoundingBoxConstraint(0.0, T_SEGMENT_MAX, t)
        if self.time_cost:
            prog.AddLinearCost(np.ones(torques.shape[0]), 0.0, t)
        nx = 2 * self.arm.ndof
        prog.AddConstraint(lambda tt, i=index: self._goal_residual(i, tt),
                           np.zeros(nx), np.zeros(nx), t, description="reach goal")
        return prog, t

    def _goal_residual(self, index, t):
        p = self._problem
        torques = self.sequences[index]

        def evaluate(tv):
            xf, grad, *_ = self.simulate(p["x_from"], torques, tv, smooth_end=p["to_rest"])
            return self.scale * (xf - p["x_to"]), self.scale[:, None] * grad
        return autodiff_constraint(t, evaluate, 0.0, np.inf)

    # ----------------------------------------------------------------- guesses
    def _trace_bounds(self):
        """(angle bounds, speed bound) of every curve the guesses trace: the joint limits
        plus ``GUESS_MARGIN``, and four times the largest velocity bound."""
        lo = float(self.arm.joint_lower[0]) - GUESS_MARGIN
        hi = float(self.arm.joint_upper[0]) + GUESS_MARGIN
        wb = 4.0 * float(max(abs(self.arm.velocity_lower[0]), abs(self.arm.velocity_upper[0])))
        return (lo, hi), wb

    def initial_guess(self, x_from, x_to, index):
        """Switch points where the two maximum-effort curves cross (one dof).

        Where the motor beats spring plus friction (|Tmax| > max|Ts| + fc) the
        speed is monotone under a bang-bang torque, so the forward curve from
        ``x_from`` under the first torque and the backward curve from ``x_to``
        under the second are graphs theta(omega); where they cross is the
        switch state (thesis Fig. 4.3).  A stiffer spring bends them back; their
        crossings are then found as polylines in the phase plane
        (``polyline_crossings``).  The curves are
        traced with the compiled integrator within the joint limits plus
        ``GUESS_MARGIN``, so a sequence whose switch lies outside them
        gets no guess: its trajectory would leave the joint limits.
        Returns a list of duration vectors (may be empty).
        """
        u1, u2 = self.sequences[index][:, 0]
        bounds, wb = self._trace_bounds()
        t1s, x1s = self.fast.trace(x_from, u1, h=self.h_max, t_max=T_SEGMENT_MAX,
                                   theta_bounds=bounds, omega_bound=wb)
        t2s, x2s = self.fast.trace(x_to, u2, h=self.h_max, backward=True, t_max=T_SEGMENT_MAX,
                                   theta_bounds=bounds, omega_bound=wb)
        found = curve_crossings(t1s, x1s, t2s, x2s, np.sign(u1))
        if not found:
            # a spring stronger than the motor bends the curves back in omega (they are then
            # no graphs theta(omega)): their crossings in the phase plane, whatever the shape
            found = polyline_crossings(t1s, x1s, t2s, x2s)[:3]
        return [np.array([a, b]) for a, b in found]

    def estimate(self, x_from, x_to) -> float:
        """Duration of the best switch-point guess [s] (inf if none), without solving.

        The guesses come from curves sampled at ``h_max``; they are within
        about 1e-5 s of the solved duration.  A planner uses this to skip
        programs that cannot win by more than a margin.
        """
        best = float("inf")
        for index in range(len(self.sequences)):
            for g in self.initial_guess(x_from, x_to, index):
                best = min(best, float(np.sum(g)))
        return best

    # ------------------------------------------------------------------- steer
    def _steer(self, x_from, x_to):
        t0 = time.perf_counter()
        # steering to rest meets the friction switch at the solution: use the smooth
        # extension inside the program, the true switch for the check below
        to_rest = bool(np.all(x_to[self.arm.ndof:] == 0.0))
        self._problem = {"x_from": x_from, "x_to": x_to, "to_rest": to_rest}
        best = None
        tried = []
        too_fast = []  # one-switch answers above the top speed: (duration, index, durations)
        all_guesses = [self.initial_guess(x_from, x_to, i) for i in range(len(self._programs))]
        # the sequence with the fastest guess first; the other only if it may win
        order = sorted(range(len(self._programs)),
                       key=lambda i: min((float(np.sum(g)) for g in all_guesses[i]),
                                         default=np.inf))
        for index in order:
            prog, t = self._programs[index]
            guesses = all_guesses[index]
            cand = {"sequence": np.sign(self.sequences[index][:, 0]).tolist()}
            if not guesses:
                cand.update(reached=False, within_limits=False, goal_error=float("inf"),
                            solver_status="not solved: no switch point within the joint limits")
                tried.append(cand)
                continue
            if best is not None and min(float(np.sum(g)) for g in guesses) > best[0] + SKIP_MARGIN:
                cand.update(reached=False, within_limits=False, goal_error=float("inf"),
                            solver_status="not solved: its guess is slower than the best")
                tried.append(cand)
                continue
            for guess in guesses[:3]:
                converged = False
                if self.newton:
                    tv, rn = newton_1dof(x_from, x_to, np.ascontiguousarray(
                        self.sequences[index][:, 0]), np.asarray(guess, dtype=float),
                        self.fast.P, self.h_max, self.scale, T_SEGMENT_MAX, NEWTON_ITERATIONS,
                        self.feasibility_tolerance, to_rest)
                    converged = rn <= self.feasibility_tolerance
                    status, info_code = "compiled Newton", 0
                if not converged:
                    res = self.solver.Solve(prog, guess, self.options)
                    tv = np.maximum(res.GetSolution(t), 0.0)
                    info_code = _solver_code(res)
                    status = str(res.get_solution_result())
                sim = self.simulate(x_from, self.sequences[index], tv)
                xf, lo, hi = sim.xf, sim.qmin, sim.qmax
                err = goal_distance(xf, x_to)
                cand.update(durations=tv.tolist(), duration=float(tv.sum()), goal_error=err,
                            solver_status=status, solver_code=info_code)
                if err <= self.goal_tolerance:
                    break
            reached = cand["goal_error"] <= self.goal_tolerance
            cand["reached"] = reached
            cand["within_limits"] = bool(reached and self.limits_ok(lo, hi))
            recorded = None
            if cand["within_limits"]:
                speeds, recorded = self.speed_check(x_from, self.sequences[index], tv)
                cand["within_velocity_limits"] = speeds
                if not speeds:
                    too_fast.append((cand["duration"], index, tv))
                cand["within_limits"] = speeds
            tried.append(cand)
            if not reached or not cand["within_limits"]:
                continue
            if best is None or cand["duration"] < best[0]:
                best = (cand["duration"], index, tv, recorded)
        held = None
        if too_fast and (best is None or min(c[0] for c in too_fast) < best[0]):
            # the fastest motion is faster than the motor's top speed: the fastest that is not
            held = self._speed_limited(x_from, x_to, tried)
        if held is not None and (best is None or held[0] < best[0]):
            _, torques, durations, recorded = held
            info = {"steering": self.name, "solver": self.solver_name,
                    "sequence": [float(np.sign(torques[0, 0])), float(np.sign(torques[-1, 0]))],
                    "candidates": tried,
                    "wall_s": time.perf_counter() - t0, "speed_limited": True}
            return self.make_result(x_from, x_to, torques, durations, info, sim=recorded)
        if best is None:
            return self._beyond_one_switch(x_from, x_to, to_rest, tried, t0)
        wall = time.perf_counter() - t0
        _, index, tv, recorded = best
        info = {"steering": self.name, "solver": self.solver_name,
                "sequence": np.sign(self.sequences[index][:, 0]).tolist(),
                "candidates": tried, "wall_s": wall}
        return self.make_result(x_from, x_to, self.sequences[index], tv, info, sim=recorded)

    # ------------------------------------------------------- the speed limits
    def _speed_limited(self, x_from, x_to, tried):
        """``_speed_limited_at`` a little below the top speed, further below where the
        motion it gives rises above the top speed (a grid step of the profile from where the
        spring begins to beat full braking, the arc before the hold reaches the hold speed
        early, and the speed rises on): the first that holds."""
        for margin in HOLD_MARGINS:
            out = self._speed_limited_at(x_from, x_to, tried, margin)
            if out is not None or "none that never turns back" in tried[-1]["solver_status"]:
                return out
        return None

    def _speed_limited_at(self, x_from, x_to, tried, margin):
        """The fastest motion that does not turn back under the top speed: the phase-plane
        profile (``monotone_speed_profile``, a
        little below the top speed) followed with the compiled integrator, arc by arc: full
        torque where the profile is at full push or braking, up to the angle where it ends
        (or the top speed), and where it holds the top speed, short constant-torque
        segments, each torque the one whose largest speed over the segment is the hold
        speed (the holding torque changes with the spring).  The last segment and the final
        arc are solved onto the goal.  Returns (duration, torques (m, 1), durations, their
        recorded simulation) or None; its record goes to ``tried``."""
        cand = {"sequence": "speed profile", "solver_status": "speed-limited profile",
                "reached": False, "within_limits": False, "goal_error": float("inf"),
                "hold_margin": margin}
        tried.append(cand)
        s = float(np.sign(x_to[0] - x_from[0]))
        top = float(self.arm.velocity_upper[0] if s > 0 else -self.arm.velocity_lower[0])
        v = top - margin
        tmax = float(self.tmax[0])
        profile = monotone_speed_profile(self.fast, x_from, x_to, tmax, v)
        if profile is None or s * x_from[1] > v or s * x_to[1] > v:
            cand["solver_status"] = "speed-limited profile: none that never turns back"
            return None
        arcs = profile_arcs(self.fast, profile[0], profile[1], s, tmax, v)
        x = np.asarray(x_from, dtype=float).copy()
        torques, durations = [], []
        h = min(self.h_max, HOLD_STEP / 4)
        for kind, th_end in arcs[:-1]:
            if kind == "hold":
                # at least one segment (a hold shorter than one still needs its own torque),
                # of equal lengths near HOLD_STEP
                n_seg = max(1, int(round(s * (th_end - x[0]) / (HOLD_STEP * v))))
                dt = max(s * (th_end - x[0]) / v, 1e-6) / n_seg
                for _ in range(n_seg):
                    w = self._holding_torque(x, s, v, dt, min(h, dt / 4))
                    if w is None:  # where the hold meets a spring the motor cannot hold
                        w = -s * tmax  # (within a grid step of the profile): full braking
                    x = self.fast.simulate(x, np.array([w]), np.array([dt]),
                                           h_max=min(h, dt / 4)).xf
                    torques.append(w)
                    durations.append(dt)
                continue
            u = kind * tmax
            d = self._time_to(x, u, s, th_end, v)
            if d is None:
                cand["solver_status"] = "speed-limited profile: an arc does not reach its end"
                return None
            x = self.simulate(x, np.array([[u]]), np.array([d])).xf
            torques.append(u)
            durations.append(d)
        # the final full-torque arc and the segment before it meet the goal (two durations)
        u_last = arcs[-1][0] * tmax
        if not torques:
            torques, durations, x = [u_last], [0.0], np.asarray(x_from, dtype=float)
        head_t, head_d = torques[:-1], durations[:-1]
        x_head = self.simulate(x_from, np.array(head_t).reshape(-1, 1),
                               np.array(head_d)).xf if head_t else np.asarray(x_from, float)
        tail = np.array([torques[-1], u_last])
        d_last = self._time_to(x, u_last, s, x_to[0], np.inf) or 0.0
        tv, rn = newton_1dof(x_head, x_to, tail, np.array([durations[-1], d_last]),
                             self.fast.P, self.h_max, self.scale, T_SEGMENT_MAX,
                             2 * NEWTON_ITERATIONS, self.feasibility_tolerance, False)
        tq = np.array(head_t + tail.tolist())[:, None]
        du = np.array(head_d + tv.tolist())
        sim = self.simulate(x_from, tq, du)
        err = goal_distance(sim.xf, x_to)
        cand.update(duration=float(du.sum()), goal_error=err, segments=len(du),
                    durations=du.tolist(), torques=tq[:, 0].tolist(),
                    profile_duration=profile_duration(*profile),
                    reached=bool(err <= self.goal_tolerance))
        cand["within_limits"] = bool(cand["reached"] and self.limits_ok(sim.qmin, sim.qmax))
        if not cand["within_limits"]:
            return None
        speeds, recorded = self.speed_check(x_from, tq, du)
        cand["within_limits"] = speeds
        return (float(du.sum()), tq, du, recorded) if speeds else None

    def _time_to(self, x, u, s, theta, v):
        """Time under torque ``u`` from ``x`` until the angle passes ``theta`` or the speed
        s * omega reaches ``v``, whichever comes first (None if neither within the
        trace)."""
        bounds, _wb = self._trace_bounds()
        ts, xs = self.fast.trace(x, u, h=self.h_max, t_max=T_SEGMENT_MAX,
                                 theta_bounds=bounds, omega_bound=1e6)
        a, w = s * xs[:, 0], s * xs[:, 1]
        for k in range(1, ts.size):
            fa = (s * theta - a[k - 1]) / (a[k] - a[k - 1]) if a[k] >= s * theta > a[k - 1] \
                else np.inf
            fw = (v - w[k - 1]) / (w[k] - w[k - 1]) if w[k] >= v > w[k - 1] else np.inf
            f = min(fa, fw)
            if np.isfinite(f):
                return float(ts[k - 1] + f * (ts[k] - ts[k - 1]))
        return None

    def _holding_torque(self, x, s, v, dt, h):
        """The constant torque whose largest speed s * omega over ``dt`` from ``x`` is ``v``
        (bisection; the speed grows with s * torque), or None where full torque cannot
        keep the speed up to it or none keeps it below."""
        tmax = float(self.tmax[0])

        def peak(w):
            r = self.fast.simulate(x, np.array([w]), np.array([dt]), h_max=h, record=True)
            return float(np.max(s * r.states[:, 1]))
        lo, hi = -s * tmax, s * tmax  # lo gives the smallest peak
        if peak(lo) > v:
            return None
        if peak(hi) <= v:
            return hi
        for _ in range(HOLD_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if peak(mid) > v:
                hi = mid
            else:
                lo = mid
        return lo

    # ------------------------------------------------------- beyond one switch
    def _beyond_one_switch(self, x_from, x_to, to_rest, tried, t0):
        """Where no one-switch motion reaches the goal within the limits: a proof that none
        exists (INFEASIBLE with its certificate), else the fastest multi-switch motion from
        the pumping chains' crossings, else NO_SOLUTION with what was tried."""
        lower, upper = float(self.arm.joint_lower[0]), float(self.arm.joint_upper[0])
        cert = braking_certificate(self.fast, x_from, x_to, float(self.tmax[0]), lower, upper,
                                   h=self.h_max)
        if cert is not None:
            return SteerResult.failure(SteerStatus.INFEASIBLE, x_from, x_to, steering=self.name,
                                       candidates=tried, certificate=cert,
                                       wall_s=time.perf_counter() - t0)
        best = None
        for signs, guess in self.multi_switch_guesses(x_from, x_to):
            cand = self._solve_sequence(signs, guess, x_from, x_to)
            tried.append(cand)
            if cand["within_limits"] and (best is None or cand["duration"] < best["duration"]):
                best = cand
        wall = time.perf_counter() - t0
        if best is None:
            return SteerResult.failure(SteerStatus.NO_SOLUTION, x_from, x_to, steering=self.name,
                                       candidates=tried, wall_s=wall)
        signs, durations = merged_arcs(best["sequence"], best["durations"])  # zero arcs dropped
        torques = np.array(signs, dtype=float)[:, None] * self.tmax
        info = {"steering": self.name, "solver": self.solver_name,
                "sequence": list(signs), "candidates": tried, "wall_s": wall,
                "multi_switch": True}
        return self.make_result(x_from, x_to, torques, durations, info)

    def multi_switch_guesses(self, x_from, x_to):
        """(signs, durations) guesses with any number of switches: where a pumping chain
        from the start (bang arcs of alternating sign, each until the arm stops) crosses one
        traced back from the goal (``chain_guesses``),
        both first signs each way; the fastest ``PUMP_GUESSES``."""
        bounds, wb = self._trace_bounds()
        torque = float(self.tmax[0])
        chains = {}
        for backward, x in ((False, x_from), (True, x_to)):
            for sign in (1.0, -1.0):
                chains[backward, sign] = pumping_chain(
                    self.fast, x, sign, torque, PUMP_ARCS, backward, self.h_max, bounds, wb,
                    T_SEGMENT_MAX)
        guesses = []
        for sf in (1.0, -1.0):
            for sb in (1.0, -1.0):
                guesses += chain_guesses(chains[False, sf], chains[True, sb], PUMP_GUESSES)
        guesses.sort(key=lambda g: float(np.sum(g[1])))
        return guesses[:PUMP_GUESSES]

    def _descend(self, torques, t, x_from, x_to, iterations: int = DESCENT_ITERATIONS):
        """Minimum time over the durations ``t`` of one structure, from a motion ``t`` that
        reaches the goal: steps along the cost's gradient projected on the tangent of the
        goal's constraint (durations at zero held there), each pulled back onto the goal by
        Gauss-Newton and kept only where it reaches the goal sooner."""
        t = np.asarray(t, dtype=float).copy()
        step = DESCENT_STEP
        tol = self.feasibility_tolerance
        for _ in range(iterations):
            grad = self.simulate(x_from, torques[:, None], t).grad * self.scale[:, None]
            free = t > 0.0
            J = grad[:, free]
            g = np.ones(int(free.sum()))
            try:
                d_free = -(g - J.T @ np.linalg.solve(J @ J.T, J @ g))
            except np.linalg.LinAlgError:
                break
            if np.linalg.norm(d_free) < 1e-9:
                break  # stationary on the constraint surface
            d = np.zeros_like(t)
            d[free] = d_free
            accepted = False
            while step > 1e-9:
                trial = np.clip(t + step * d, 0.0, T_SEGMENT_MAX)
                tn, rn = newton_1dof(x_from, x_to, torques, trial, self.fast.P, self.h_max,
                                     self.scale, T_SEGMENT_MAX, NEWTON_ITERATIONS, tol, False)
                if rn <= tol and tn.sum() < t.sum() - 1e-12:
                    t, accepted = tn, True
                    step *= 2.0
                    break
                step *= 0.5
            if not accepted:
                break
        return t

    def _sequence_program(self, signs):
        """The minimum-time program over the durations of one switching structure (cached)."""
        key = tuple(signs)
        if key not in self._multi_programs:
            torques = np.array(signs, dtype=float)[:, None] * self.tmax
            prog = MathematicalProgram()
            t = prog.NewContinuousVariables(len(signs), "t")
            prog.AddBoundingBoxConstraint(0.0, T_SEGMENT_MAX, t)
            prog.AddLinearCost(np.ones(len(signs)), 0.0, t)

            def residual(tt):
                p = self._problem

                def evaluate(tv):
                    xf, grad, *_ = self.simulate(p["x_from"], torques, tv,
                                                 smooth_end=p["to_rest"])
                    return self.scale * (xf - p["x_to"]), self.scale[:, None] * grad
                return autodiff_constraint(tt, evaluate, 0.0, np.inf)
            prog.AddConstraint(residual, np.zeros(2), np.zeros(2), t, description="reach goal")
            self._multi_programs[key] = (prog, t, torques)
        return self._multi_programs[key]

    def _solve_sequence(self, signs, guess, x_from, x_to):
        """One multi-switch structure solved for minimum time from ``guess``: its candidate
        record (durations, duration, goal error, whether it reached the goal within the
        joint limits)."""
        prog, t, torques = self._sequence_program(signs)
        # no smooth end: it keeps the last arc's friction mode through every zero crossing
        # of the arc, and a pumping arc that starts from a turning point has one at its start
        to_rest = False
        self._problem = {"x_from": x_from, "x_to": x_to, "to_rest": to_rest}
        # the chains' crossing is interpolated between samples, and a stiff spring makes the
        # end state sensitive to the early arcs: Gauss-Newton onto the goal first, so that
        # SNOPT starts from a motion that reaches it (and that motion stands if SNOPT fails)
        start, rn = newton_1dof(x_from, x_to, np.ascontiguousarray(torques[:, 0]),
                                np.asarray(guess, dtype=float), self.fast.P, self.h_max,
                                self.scale, T_SEGMENT_MAX, 4 * NEWTON_ITERATIONS,
                                self.feasibility_tolerance, to_rest)
        if rn <= self.feasibility_tolerance:
            # the switches of a pumping chain sit where the arm stops, where the end state
            # has kinks in the durations that stall SNOPT's quasi-Newton steps: descend along
            # the goal's constraint surface instead
            status, code = "projected descent", 0
            tv = self._descend(torques[:, 0], start, x_from, x_to)
        else:  # Gauss-Newton did not reach the goal from the guess: SNOPT from it
            res = self.solver.Solve(prog, np.asarray(guess, dtype=float), self._multi_options)
            status, code = "SNOPT " + str(res.get_solution_result()), _solver_code(res)
            tv = np.clip(res.GetSolution(t), 0.0, T_SEGMENT_MAX)
        sim = self.simulate(x_from, torques, tv)
        err = goal_distance(sim.xf, x_to)
        reached = err <= self.goal_tolerance
        cand = {"sequence": [float(s) for s in signs], "durations": tv.tolist(),
                "duration": float(tv.sum()), "goal_error": err,
                "guess_duration": float(np.sum(guess)), "solver_status": status,
                "solver_code": code, "reached": bool(reached),
                "within_limits": bool(reached and self.limits_ok(sim.qmin, sim.qmax))}
        if cand["within_limits"]:
            cand["within_velocity_limits"], _sim = self.speed_check(x_from, torques, tv)
            cand["within_limits"] = cand["within_velocity_limits"]
        return cand


def _solver_code(res) -> int:
    try:
        details = res.get_solver_details()
        return int(getattr(details, "info", -1))
    except Exception:  # noqa: BLE001 - IPOPT details have no 'info'
        return -1
