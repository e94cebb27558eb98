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

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import IpoptSolver, MathematicalProgram, SnoptSolver, SolverOptions

from ..errors import ParameterError
from .analytic import SEQUENCES_1DOF, switch_candidates
from .common import SteeringBase, goal_distance, state_scale
from .result import SteerResult, SteerStatus

#: SNOPT exit codes meaning "the constraints look infeasible" (SNOPT manual 8.6).
_SNOPT_INFEASIBLE = {11, 12, 13, 14, 15, 16}
#: Longest segment a program may choose [s]; the one-dof arm crosses its whole
#: range in about 0.4 s.
T_SEGMENT_MAX = 2.0


class BangBangSteering(SteeringBase):
    """Time-optimal bang-bang steering solved by SNOPT (or IPOPT) through Drake."""

    name = "bang-bang"

    def __init__(self, arm, solver: str = "snopt", max_iterations: int = 60,
                 feasibility_tolerance: float = 1e-10, **kw):
        super().__init__(arm, **kw)
        if arm.ndof != 1:
            raise ParameterError("bang-bang steering for the two-dof arm is not built yet")
        self.tmax = np.asarray(arm.torque_limits, dtype=float)
        self.inertia = float(arm.mass_matrix([0.0])[0, 0])
        self.scale = state_scale(arm.ndof)
        if solver == "snopt":
            self.solver = SnoptSolver()
            self.options = SolverOptions()
            sid = self.solver.solver_id()
            self.options.SetOption(sid, "Major feasibility tolerance", feasibility_tolerance)
            self.options.SetOption(sid, "Major optimality tolerance", 1e-8)
            self.options.SetOption(sid, "Major iterations limit", max_iterations)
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
        prog.AddLinearCost(np.ones(torques.shape[0]), 0.0, t)
        nx = 2 * self.arm.ndof
        prog.AddConstraint(lambda tt, i=index: self._goal_residual(i, tt),
                           np.zeros(nx), np.zeros(nx), t, description="reach goal")
        return prog, t

    def _goal_residual(self, index, t):
        p = self._problem
        torques = self.sequences[index]
        smooth = p["to_rest"]
        if t.dtype == object:
            tv = np.maximum(ExtractValue(t).reshape(-1), 0.0)
            xf, grad, *_ = self.simulate(p["x_from"], torques, tv, smooth_end=smooth)
            c = self.scale * (xf - p["x_to"])
            J = self.scale[:, None] * grad
            return InitializeAutoDiff(c, J @ ExtractGradient(t)).reshape(-1)
        tv = np.maximum(np.asarray(t, dtype=float), 0.0)
        xf, *_ = self.simulate(p["x_from"], torques, tv, smooth_end=smooth)
        return self.scale * (xf - p["x_to"])

    # ----------------------------------------------------------------- guesses
    def initial_guess(self, x_from, x_to, index):
        """Durations from the constant-torque approximation of the same sequence."""
        s = np.sign(self.sequences[index][:, 0])
        fc, fv = float(self.arm.coulomb[0]), float(self.arm.viscous[0])

        def const(theta, omega, direction):
            moving = np.sign(omega) if omega != 0.0 else direction
            return self.fast.spring_torque(theta) - fc * moving - fv * omega

        guesses = []
        for F1, F2 in ((const(x_from[0], x_from[1], s[0]), const(x_to[0], x_to[1], -s[1])),
                       (0.0, 0.0)):
            a1 = (F1 + s[0] * self.tmax[0]) / self.inertia
            a2 = (F2 + s[1] * self.tmax[0]) / self.inertia
            for t1, t2, _v in switch_candidates(x_from[0], x_from[1], x_to[0], x_to[1], a1, a2):
                guesses.append(np.array([t1, t2]))
            if guesses:
                break
        return guesses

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
        for index, (prog, t) in enumerate(self._programs):
            guesses = self.initial_guess(x_from, x_to, index) or [np.full(t.size, 0.1)]
            cand = {"sequence": np.sign(self.sequences[index][:, 0]).tolist()}
            for guess in guesses[:2]:
                res = self.solver.Solve(prog, guess, self.options)
                tv = np.maximum(res.GetSolution(t), 0.0)
                xf, _g, lo, hi, _ts, _xs = self.simulate(x_from, self.sequences[index], tv)
                err = goal_distance(xf, x_to)
                info_code = _solver_code(res)
                cand.update(durations=tv.tolist(), duration=float(tv.sum()), goal_error=err,
                            solver_status=str(res.get_solution_result()), solver_code=info_code)
                if err <= self.goal_tolerance:
                    break
            reached = cand["goal_error"] <= self.goal_tolerance
            cand["reached"] = reached
            cand["within_limits"] = bool(reached and self.limits_ok(lo, hi))
            tried.append(cand)
            if not reached:
                if info_code in _SNOPT_INFEASIBLE or res.get_solution_result().name == "kInfeasibleConstraints":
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
