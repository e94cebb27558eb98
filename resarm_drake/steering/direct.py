"""Direct-shooting steering with piecewise-constant or piecewise-linear torques (thesis 6.7).

The comparison steering functions of thesis 6.7.2: ten control intervals
(piecewise constant, PWC) or ten control points (piecewise linear, PWL),
both motors, plus one design variable t that sets every interval's length
(t in [0.01, 0.2] s, so the motion lasts 10 t or 9 t).  The thesis minimized
``||x_goal - x|| + 5 t`` with fmincon and GlobalSearch; here each start is one
Drake ``MathematicalProgram``: minimize t subject to the scaled goal
residual being zero and the torque limits, solved by SNOPT.  Gradients are
forward differences of the compiled integrator (21 variables); the
integration step is the study's ``h`` (0.01 or 0.001 s).  A PWL control is
integrated as a piecewise-constant hold of the linear interpolation at
``PWL_HOLD`` sub-intervals per interval, each at its midpoint value
(the integration step is ``h`` either way).

This is a comparison baseline: it is slower than the bang-bang steering by
orders of magnitude, as the thesis found.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.solvers import MathematicalProgram, SnoptSolver

from ..arms.fast import simulate_2dof
from ..errors import ParameterError
from .common import SteeringBase, goal_distance, state_scale
from .result import SteerResult, SteerStatus
from .solvers import autodiff_constraint, snopt_options

T_BOUNDS = (0.01, 0.2)
FD_STEP = 1e-7
#: Piecewise-constant hold steps per interval of a piecewise-linear control.
PWL_HOLD = 10


class PiecewiseControlSteering(SteeringBase):
    """PWC / PWL direct shooting over 10 intervals or points, one program per start."""

    def __init__(self, arm, kind: str = "constant", intervals: int = 10, h: float = 0.01,
                 starts: int = 1, seed: int = 0, max_iterations: int = 200,
                 tolerance: float = 1e-6, **kw):
        super().__init__(arm, h_max=h, goal_tolerance=tolerance, **kw)
        if arm.ndof != 2:
            raise ParameterError("the piecewise-control comparison is for the two-dof arm")
        if kind not in ("constant", "linear"):
            raise ParameterError(f"kind must be 'constant' or 'linear', got {kind!r}")
        self.kind = kind
        self.name = f"pw{kind[0]}-{h:g}"
        self.n = int(intervals)
        self.starts = int(starts)
        self.rng = np.random.default_rng(seed)
        self.scale = state_scale(2)
        self.tmax = np.asarray(arm.torque_limits, dtype=float)
        self.nsub = PWL_HOLD if kind == "linear" else 1
        self.solver = SnoptSolver()
        self.options = snopt_options(1e-8, 1e-6, max_iterations, derivative_linesearch=False)
        self._problem = {}
        self.prog, self.z = self._build()

    def segments_of(self, z):
        """(torques (m, 2), durations (m,)) of the decision vector z = [u (n, 2) flat, t]."""
        u = z[:-1].reshape(self.n, 2)
        t = float(z[-1])
        if self.kind == "constant":
            return u.copy(), np.full(self.n, t)
        k = self.nsub
        frac = (np.arange(k) + 0.5) / k
        rows = [u[i] + (u[i + 1] - u[i]) * f for i in range(self.n - 1) for f in frac]
        return np.array(rows), np.full(len(rows), t / k)

    def _end(self, z):
        tq, du = self.segments_of(z)
        xf, *_ = simulate_2dof(self._problem["x_from"], np.ascontiguousarray(tq), du, self.fast.P,
                               self.h_max, False, False, False)
        return self.scale * (xf - self._problem["x_to"])

    def _residual(self, z):
        def evaluate(zv):  # the end-state residual and its forward-difference Jacobian
            r0 = self._end(zv)
            J = np.empty((4, zv.size))
            for i in range(zv.size):
                zp = zv.copy()
                zp[i] += FD_STEP
                J[:, i] = (self._end(zp) - r0) / FD_STEP
            return r0, J
        return autodiff_constraint(z, evaluate, value=self._end)

    def _build(self):
        prog = MathematicalProgram()
        z = prog.NewContinuousVariables(2 * self.n + 1, "z")
        lo = np.r_[np.tile(-self.tmax, self.n), T_BOUNDS[0]]
        hi = np.r_[np.tile(self.tmax, self.n), T_BOUNDS[1]]
        prog.AddBoundingBoxConstraint(lo, hi, z)
        prog.AddLinearCost(np.r_[np.zeros(2 * self.n), 1.0], 0.0, z)
        prog.AddConstraint(self._residual, np.zeros(4), np.zeros(4), z, description="goal")
        return prog, z

    def _steer(self, x_from, x_to):
        t0 = time.perf_counter()
        self._problem = {"x_from": x_from, "x_to": x_to}
        guesses = [np.r_[np.zeros(2 * self.n), 0.1]]  # the thesis's initial guess
        for _ in range(self.starts - 1):
            guesses.append(np.r_[self.rng.uniform(-1, 1, (self.n, 2)).reshape(-1)
                                 * np.tile(self.tmax, self.n),
                                 self.rng.uniform(*T_BOUNDS)])
        best = None
        for g in guesses:
            res = self.solver.Solve(self.prog, g, self.options)
            z = res.GetSolution(self.z)
            tq, du = self.segments_of(z)
            xf, *_ = simulate_2dof(x_from, np.ascontiguousarray(tq), du, self.fast.P, self.h_max,
                                   False, False, False)
            err = goal_distance(xf, x_to)
            if err <= self.goal_tolerance and (best is None or du.sum() < best[0]):
                best = (float(du.sum()), tq, du)
        wall = time.perf_counter() - t0
        if best is None:
            return SteerResult.failure(SteerStatus.NO_SOLUTION, x_from, x_to, steering=self.name,
                                       wall_s=wall)
        _, tq, du = best
        return self.make_result(x_from, x_to, tq, du, {"steering": self.name, "wall_s": wall})
