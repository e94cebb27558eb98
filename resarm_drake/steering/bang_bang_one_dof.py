"""Numerical bang-bang steering as Drake MathematicalPrograms (thesis 5.5, 6.3).

For each candidate switching structure (a fixed sequence of torque vectors,
each component at +-Tmax) one MathematicalProgram is solved over the
segment durations t >= 0:

    minimize    sum(t)
    subject to  W (x(t) - x_goal) = 0,

where x(t) is the end state of the compiled integrator
(:mod:`resarm_drake.arms.fast`) and W the scaled metric of eq. 4.28.  The
constraint's Jacobian is exact: the integrator propagates the
state-transition matrix, with saltation where friction switches, so
``dx/dt_i = Phi(T, s_i) f_i(x(s_i))``.  The thesis instead penalized the goal
distance in the cost (eq. 5.28); with the goal as a constraint the program
reaches it to the solver's feasibility tolerance, far inside
:data:`~resarm_drake.steering.common.GOAL_TOLERANCE`.

For one dof the candidates are the two one-switch sequences (+-, -+), the
structure Pontryagin's principle gives (thesis 5.3).  Initial guesses come
from the approximate analytic steering (constant spring and friction
torque), so that SNOPT starts near the root.  Every candidate's trajectory is
checked against the joint limits and the fastest feasible one wins.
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
from .result import SteerResult, SteerStatus
from .solvers import autodiff_constraint, snopt_options

#: SNOPT exit codes meaning "the constraints look infeasible" (SNOPT manual 8.6).
_SNOPT_INFEASIBLE = {11, 12, 13, 14, 15, 16}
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
    interpolation on the samples.  The reference that :func:`curve_crossings` (compiled,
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
    """:func:`curve_crossings_numpy` from its monotonicity check on (both curves with at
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
    interpolation on the samples.  Compiled (:func:`_crossings`); the numpy code it replaced
    (:func:`curve_crossings_numpy`, about half of a ra1 steering call) gives the same bits.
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
    def initial_guess(self, x_from, x_to, index):
        """Switch points where the two maximum-effort curves cross (one dof).

        Under a bang-bang torque the one-dof arms' speed is monotone (the
        motor beats spring plus friction, |Tmax| > max|Ts| + fc), so the
        forward curve from ``x_from`` under the first torque and the backward
        curve from ``x_to`` under the second are graphs theta(omega); where
        they cross is the switch state (thesis Fig. 4.3).  The curves are
        traced with the compiled integrator within the joint limits plus
        :data:`GUESS_MARGIN`, so a sequence whose switch lies outside them
        gets no guess: its trajectory would leave the joint limits.
        Returns a list of duration vectors (may be empty).
        """
        u1, u2 = self.sequences[index][:, 0]
        lo = float(self.arm.joint_lower[0]) - GUESS_MARGIN
        hi = float(self.arm.joint_upper[0]) + GUESS_MARGIN
        wb = 4.0 * float(max(abs(self.arm.velocity_lower[0]), abs(self.arm.velocity_upper[0])))
        t1s, x1s = self.fast.trace(x_from, u1, h=self.h_max, t_max=T_SEGMENT_MAX,
                                   theta_bounds=(lo, hi), omega_bound=wb)
        t2s, x2s = self.fast.trace(x_to, u2, h=self.h_max, backward=True, t_max=T_SEGMENT_MAX,
                                   theta_bounds=(lo, hi), omega_bound=wb)
        return [np.array([a, b]) for a, b in curve_crossings(t1s, x1s, t2s, x2s, np.sign(u1))]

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
        n_infeasible = 0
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
                n_infeasible += 1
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
            tried.append(cand)
            if not reached:
                if info_code in _SNOPT_INFEASIBLE or status == "SolutionResult.kInfeasibleConstraints":
                    n_infeasible += 1
                continue
            if not cand["within_limits"]:
                n_infeasible += 1
                continue
            if best is None or cand["duration"] < best[0]:
                best = (cand["duration"], index, tv)
        wall = time.perf_counter() - t0
        if best is None:
            status = (SteerStatus.INFEASIBLE if n_infeasible == len(self._programs)
                      else SteerStatus.SOLVER_FAILURE)
            return SteerResult.failure(status, x_from, x_to, steering=self.name,
                                       candidates=tried, wall_s=wall)
        _, index, tv = best
        info = {"steering": self.name, "solver": self.solver_name,
                "sequence": np.sign(self.sequences[index][:, 0]).tolist(),
                "candidates": tried, "wall_s": wall}
        return self.make_result(x_from, x_to, self.sequences[index], tv, info)


def _solver_code(res) -> int:
    try:
        details = res.get_solver_details()
        return int(getattr(details, "info", -1))
    except Exception:  # noqa: BLE001 - IPOPT details have no 'info'
        return -1
