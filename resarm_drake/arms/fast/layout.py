"""Layout of the packed parameter vector the compiled kernels read.

The parameters of one arm travel as one float array (``pack_params``);
the module-level integers index it.  The lowest layer of
``resarm_drake.arms.fast``: it imports nothing from the package.
"""

from __future__ import annotations

import numpy as np

from ...errors import ParameterError
from ..params import ArmParams, SpringTable

# layout of the packed parameter vector
NDOF, HAS_SPRING = 0, 1
SP_R1, SP_R2, SP_RATIO, SP_DL, SP_D, SP_K, SP_L0, SP_F0 = range(2, 10)
FC0, FV0, FC1, FV1 = range(10, 14)
TMAX0, TMAX1 = 14, 15
A1, I2P, M2, L1, C2 = range(16, 21)  # A1: link 1 + rotor 1 about joint 1
J00, J01, J10, J11 = range(21, 25)
#: Tabulated spring (``resarm_drake.arms.fast.kernels.with_spring_table``): 1 when the
#: table is present, the angle of its first knot [rad], 1 / knot spacing [1/rad], the number
#: of knots; the knots' torque and slope follow the NPARAMS fixed entries, interleaved
#: (torque, slope, torque, ...).  A spring given as a table (``SpringTable``) is one
#: with SP_R1 = 0 (no closed form): outside its knots its end torques hold.
SP_TABLE, SP_T0, SP_TINV, SP_TN = range(25, 29)
#: Gravity's moment on joint 1 of a vertical one-dof arm, g m1 lc1 [Nm]: its torque is
#: -GM cos(theta1).
GM = 29
#: Gravity on a vertical two-dof arm: g (m1 c1 + m2 l1) and g m2 c2 [Nm]; its generalized
#: forces are -GA cos q1 - GB cos(q1 + q2) and -GB cos(q1 + q2).
GA, GB = 30, 31
NPARAMS = 32


def pack_params(p: ArmParams) -> np.ndarray:
    """Pack an ``ArmParams`` into the float vector the compiled code reads."""
    v = np.zeros(NPARAMS)
    v[NDOF] = p.ndof
    table = None
    if isinstance(p.spring, SpringTable):
        s = p.spring
        v[HAS_SPRING] = v[SP_TABLE] = 1.0
        v[SP_T0], v[SP_TINV], v[SP_TN] = s.angle_start, 1.0 / s.angle_step, len(s.torque)
        table = np.column_stack([s.torque, s.slopes]).ravel()
    elif p.spring is not None:
        s = p.spring
        v[HAS_SPRING] = 1.0
        v[SP_R1:SP_F0 + 1] = [s.r1, s.r2, s.ratio, s.dl, s.d, s.k, s.l0, s.f0]
    v[FC0], v[FV0] = p.friction[0].coulomb, p.friction[0].viscous
    v[TMAX0] = p.motors[0].max_torque
    l1 = p.links[0]
    v[A1] = l1.inertia_com + l1.mass * l1.com_distance**2 + p.motors[0].reflected_inertia
    v[J00] = p.motor_jacobian[0][0]
    if p.ndof == 1 and p.gravity > 0.0:
        v[GM] = p.gravity * l1.mass * l1.com_distance
    if p.ndof == 2:
        l2 = p.links[1]
        v[GA] = p.gravity * (l1.mass * l1.com_distance + l2.mass * l1.length)
        v[GB] = p.gravity * l2.mass * l2.com_distance
        v[FC1], v[FV1] = p.friction[1].coulomb, p.friction[1].viscous
        v[TMAX1] = p.motors[1].max_torque
        v[I2P] = l2.inertia_com + p.motors[1].reflected_inertia
        v[M2], v[L1], v[C2] = l2.mass, l1.length, l2.com_distance
        v[J01], v[J10], v[J11] = p.motor_jacobian[0][1], p.motor_jacobian[1][0], p.motor_jacobian[1][1]
    elif p.ndof != 1:
        raise ParameterError("the compiled path supports one- and two-dof arms")
    return v if table is None else np.concatenate([v, table])


def gravity_bound(P) -> np.ndarray:
    """The largest |generalized force| of gravity on each joint of a vertical two-dof arm
    [Nm] (zeros for one dof, whose gravity is in the spring's torque, and when horizontal)."""
    if int(P[NDOF]) == 1:
        return np.zeros(1)
    return np.array([abs(P[GA]) + abs(P[GB]), abs(P[GB])])
