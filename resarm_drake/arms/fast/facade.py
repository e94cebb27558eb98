"""The Python face of the compiled kernels: one object per arm holding its packed parameters."""

from __future__ import annotations

import numpy as np

from ..params import ArmParams
from .kernels import acceleration, bias_term, mass_matrix, spring_torque_and_slope
from .layout import pack_params
from .one_dof import simulate_1dof, trace_1dof
from .results import SimResult
from .two_dof import simulate_2dof


class FastArm:
    """Holds the packed parameters of one arm and calls the compiled kernels."""

    def __init__(self, params: ArmParams):
        self.params = params
        self.ndof = params.ndof
        self.P = pack_params(params)

    def mass_matrix(self, q):
        return mass_matrix(np.asarray(q, dtype=float), self.P)

    def bias_term(self, q, v):
        return bias_term(np.asarray(q, dtype=float), np.asarray(v, dtype=float), self.P)

    def spring_torque(self, theta):
        return spring_torque_and_slope(float(theta), self.P)[0]

    def acceleration(self, x, tau, rest_tol=0.0):
        vdot, fr, stuck = acceleration(np.asarray(x, dtype=float),
                                       np.asarray(tau, dtype=float), self.P, float(rest_tol))
        return vdot, fr, tuple(bool(s) for s in stuck)

    def simulate(self, x0, torques, durations, h_max=1e-3, record=False,
                 smooth_end=False) -> SimResult:
        """Piecewise-constant torques, either arm: a ``SimResult`` (end state, d end /
        d durations, joint extrema, recorded samples, segment end states).

        See ``simulate_1dof`` and
        ``simulate_2dof``.
        """
        if self.ndof == 2:
            r = self.simulate_full(x0, torques, durations, h_max, record, smooth_end)
            return SimResult(r.xf, r.grad, r.qmin, r.qmax, r.times, r.states, r.segment_ends)
        tq = np.ascontiguousarray(np.asarray(torques, dtype=float).reshape(-1))
        du = np.ascontiguousarray(np.asarray(durations, dtype=float).reshape(-1))
        return simulate_1dof(np.asarray(x0, dtype=float), tq, du, self.P, float(h_max), bool(record),
                             bool(smooth_end))

    def simulate_full(self, x0, torques, durations, h_max=1e-3, record=False, smooth_end=False,
                      with_phi=True):
        """Two-dof integration with every output of
        ``simulate_2dof`` (a ``TwoDofSimResult``)."""
        if self.ndof != 2:
            raise NotImplementedError("simulate_full is the two-dof integrator")
        tq = np.ascontiguousarray(np.asarray(torques, dtype=float).reshape(-1, 2))
        du = np.ascontiguousarray(np.asarray(durations, dtype=float).reshape(-1))
        return simulate_2dof(np.asarray(x0, dtype=float).reshape(-1).copy(), tq, du, self.P,
                             float(h_max), bool(record), bool(smooth_end), bool(with_phi))

    def trace(self, x0, torque, h=1e-3, backward=False, t_max=2.0,
              theta_bounds=(-10.0, 10.0), omega_bound=100.0):
        """Constant-torque curve through ``x0``; see ``trace_1dof``."""
        if self.ndof != 1:
            raise NotImplementedError("curve tracing covers one-dof arms")
        return trace_1dof(np.asarray(x0, dtype=float).reshape(-1), float(np.ravel(torque)[0]),
                          self.P, float(h), bool(backward), float(t_max), float(theta_bounds[0]),
                          float(theta_bounds[1]), float(omega_bound))
