"""SNOPT options shared by the programs built on the compiled integrators."""

from __future__ import annotations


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
