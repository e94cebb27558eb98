"""Compiled closed-form dynamics and integrators (numba) for the steering hot loops.

Modules, each importing only those above it:

* ``.layout``   the packed parameter vector (``pack_params``, its indices);
* ``.results``  the integrators' named results (``SimResult``, ``TwoDofSimResult``);
* ``.kernels``  spring, mass matrix, bias term, the coupled sticking rule;
* ``.one_dof``  the one-dof integrator and curve tracer;
* ``.two_dof``  the two-dof integrator (friction modes, saltation, exact gradients);
* ``.facade``   ``FastArm``, the Python face.
"""

from .facade import FastArm
from .kernels import acceleration, bias_term, mass_matrix, motor_jacobian, spring_torque_and_slope
from .layout import NPARAMS, pack_params
from .one_dof import simulate_1dof, trace_1dof
from .results import SimResult, TwoDofSimResult
from .two_dof import simulate_2dof, simulate_2dof_sensitivity

__all__ = ["NPARAMS", "FastArm", "SimResult", "TwoDofSimResult", "acceleration", "bias_term",
           "mass_matrix", "motor_jacobian", "pack_params", "simulate_1dof", "simulate_2dof",
           "simulate_2dof_sensitivity", "spring_torque_and_slope", "trace_1dof"]
