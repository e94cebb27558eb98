"""Pieces shared by the programs built on the compiled integrators: SNOPT options, AutoDiff."""

from __future__ import annotations

import numpy as np


def autodiff_constraint(t, evaluate, lo: float | None = None, hi: float | None = None,
                        value=None):
    """A constraint value for Drake, from ``evaluate(x) -> (value, d value / d x)``.

    ``t`` is what Drake passes: floats, or AutoDiffXd when it wants the gradient,
    in which case the chain rule ``d value / d t = J @ d t / d (decision variables)``
    is applied.  With ``lo`` / ``hi`` the values are clipped to [lo, hi] before
    evaluating (SNOPT may step a little outside the bounds of durations).
    ``value(x)``: a cheaper function for the value alone (e.g. when the Jacobian
    is taken by finite differences); by default ``evaluate(x)[0]``.
    """
    def clip(x):
        return x if lo is None and hi is None else np.clip(x, lo, hi)

    if t.dtype == object:
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
        val, jac = evaluate(clip(ExtractValue(t).reshape(-1)))
        return InitializeAutoDiff(val, jac @ ExtractGradient(t)).reshape(-1)
    x = clip(np.asarray(t, dtype=float).reshape(-1))
    return value(x) if value is not None else evaluate(x)[0]


def add_sparse_constraint(prog, evaluate, lower, upper, variables, pattern, value=None):
    """Add to ``prog`` one constraint ``lower <= g(z) <= upper`` over ``variables``, whose
    Jacobian is nonzero only at ``pattern`` (a list of (row, column) pairs).

    ``evaluate(z) -> (g, dense d g / d z)`` and ``value`` as in ``autodiff_constraint``.
    Many small constraints (one per knot) cost a Python call each per evaluation; one
    constraint over a block of knots costs one, and the pattern keeps SNOPT's Jacobian
    as sparse as the small ones'.
    """
    binding = prog.AddConstraint(lambda t: autodiff_constraint(t, evaluate, value=value),
                                 np.asarray(lower, dtype=float), np.asarray(upper, dtype=float),
                                 variables)
    binding.evaluator().SetGradientSparsityPattern(pattern)
    return binding


def snopt_options(feasibility_tolerance: float = 1e-9, optimality_tolerance: float = 1e-8,
                  max_iterations: int = 100, derivative_linesearch: bool = True):
    """Drake ``SolverOptions`` for SNOPT: tolerances, iteration limit, line search.

    Every SNOPT program of the package takes its options from here.  The
    programs on the compiled integrators come with exact gradients and use the
    derivative line search (``Nonderivative linesearch`` 0); with
    ``derivative_linesearch=False`` SNOPT's own default is left as it is (the
    direct-shooting and collocation programs).
    """
    from pydrake.solvers import SnoptSolver, SolverOptions

    options = SolverOptions()
    sid = SnoptSolver().solver_id()
    options.SetOption(sid, "Major feasibility tolerance", feasibility_tolerance)
    options.SetOption(sid, "Major optimality tolerance", optimality_tolerance)
    options.SetOption(sid, "Major iterations limit", int(max_iterations))
    if derivative_linesearch:
        options.SetOption(sid, "Nonderivative linesearch", 0)
    return options
