"""Pieces shared by the programs built on the compiled integrators: SNOPT options, AutoDiff."""

from __future__ import annotations

import numpy as np


def autodiff_constraint(t, evaluate, lo: float, hi: float):
    """A constraint value for Drake, from ``evaluate(durations) -> (value, d value / d durations)``.

    ``t`` is what Drake passes: floats, or AutoDiffXd when it wants the gradient,
    in which case the chain rule ``d value / d t = J @ d t / d (decision variables)``
    is applied.  The durations are clipped to [lo, hi] before evaluating (SNOPT may
    step a little outside the bounds).
    """
    if t.dtype == object:
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
        value, jac = evaluate(np.clip(ExtractValue(t).reshape(-1), lo, hi))
        return InitializeAutoDiff(value, jac @ ExtractGradient(t)).reshape(-1)
    return evaluate(np.clip(np.asarray(t, dtype=float), lo, hi))[0]


def snopt_options(feasibility_tolerance: float = 1e-9, optimality_tolerance: float = 1e-8,
                  max_iterations: int = 100):
    """Drake ``SolverOptions`` for SNOPT: tolerances, iteration limit, derivative line search.

    The constraints come with exact gradients from the integrators, so the
    derivative line search is used (``Nonderivative linesearch`` 0).
    """
    from pydrake.solvers import SnoptSolver, SolverOptions

    options = SolverOptions()
    sid = SnoptSolver().solver_id()
    options.SetOption(sid, "Major feasibility tolerance", feasibility_tolerance)
    options.SetOption(sid, "Major optimality tolerance", optimality_tolerance)
    options.SetOption(sid, "Major iterations limit", int(max_iterations))
    options.SetOption(sid, "Nonderivative linesearch", 0)
    return options
