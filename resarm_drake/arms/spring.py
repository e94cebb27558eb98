"""The parallel spring mechanism of the Resonating Arm (thesis Appendix A).

The spring joins a point on the large pulley (radius r1, turning with the
link angle theta) to a point on the small pulley (radius r2, turning with
R*theta).  With

    A = dl + r1 + r2 - r2 cos(R theta) - r1 cos(theta)
    B = r2 sin(R theta) + r1 sin(theta)
    dL = sqrt(A^2 + B^2) + d - l0                  (elongation, eq. A.6)
    Ep = k/2 dL^2 + F0 dL                           (eq. A.7)
    Ts = -dEp/dtheta = -(F0 + k dL) (A A' + B B') / sqrt(A^2 + B^2)

the torque has stable zeros at 0 and +-0.878 rad and unstable zeros at
+-0.704 rad (docs/model.md).  ``spring_torque`` is written once for any Drake
scalar (float, AutoDiffXd, symbolic Expression) and ``SpringForce`` is a
Drake system that applies it to joint 1 of a MultibodyPlant.  A spring given as a
torque table (``SpringTable``) is its cubic Hermite
interpolant, the same function the compiled kernels evaluate.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import cos, sin, sqrt
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from .params import SpringParams, SpringTable


def spring_elongation(theta, sp: SpringParams):
    """Spring elongation dL(theta) [m] of eq. A.6, for any Drake scalar."""
    a = sp.dl + sp.r1 + sp.r2 - sp.r2 * cos(sp.ratio * theta) - sp.r1 * cos(theta)
    b = sp.r2 * sin(sp.ratio * theta) + sp.r1 * sin(theta)
    return sqrt(a * a + b * b) + sp.d - sp.l0


def spring_energy(theta, sp: SpringParams):
    """Potential energy Ep(theta) [J] of eq. A.7."""
    dl = spring_elongation(theta, sp)
    return 0.5 * sp.k * dl * dl + sp.f0 * dl


def _value(theta) -> float | None:
    """The float value of a Drake scalar (None for a symbolic Expression)."""
    if isinstance(theta, (float, int, np.floating)):
        return float(theta)
    value = getattr(theta, "value", None)
    if callable(value):
        return float(value())
    return None


def table_torque(theta, table: SpringTable):
    """The torque of a ``SpringTable`` at ``theta``: the cubic Hermite interpolant of
    its torques and central-difference slopes; the end torques outside it.  For float and
    AutoDiffXd (the interval from the value); a symbolic Expression gets the first
    interval's cubic (Drake probes the system's sparsity with it)."""
    y = table.torque
    d = table.slopes
    n, h = len(y), table.angle_step
    v = _value(theta)
    u = 0.0 if v is None else (v - table.angle_start) / h
    if v is not None and u < 0.0:
        return theta * 0.0 + y[0]
    if v is not None and u >= n - 1:
        return theta * 0.0 + y[-1]
    k = min(int(u), n - 2)
    s = (theta - (table.angle_start + k * h)) / h
    s2 = s * s
    s3 = s2 * s
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * y[k] + (s3 - 2.0 * s2 + s) * (h * d[k])
            + (3.0 * s2 - 2.0 * s3) * y[k + 1] + (s3 - s2) * (h * d[k + 1]))


def spring_torque(theta, sp: SpringParams | SpringTable):
    """Spring torque Ts(theta) = -dEp/dtheta [Nm] on the link, for any Drake scalar."""
    if isinstance(sp, SpringTable):
        return table_torque(theta, sp)
    r = sp.ratio
    a = sp.dl + sp.r1 + sp.r2 - sp.r2 * cos(r * theta) - sp.r1 * cos(theta)
    b = sp.r2 * sin(r * theta) + sp.r1 * sin(theta)
    da = r * sp.r2 * sin(r * theta) + sp.r1 * sin(theta)
    db = r * sp.r2 * cos(r * theta) + sp.r1 * cos(theta)
    length = sqrt(a * a + b * b)
    tension = sp.f0 + sp.k * (length + sp.d - sp.l0)
    return -tension * (a * da + b * db) / length


@TemplateSystem.define("SpringForce_")
def SpringForce_(T):
    """Spring torque on motor axis 0 as generalized forces, for float and AutoDiffXd.

    Input port ``state`` takes the plant state [q, v]; output port
    ``generalized_force`` gives ``J^T [Ts(q0), 0, ...]``, where J is the
    arm's motor Jacobian (its first column for the spring axis).  Connect it
    to the plant's ``applied_generalized_force`` input port.
    """

    class Impl(LeafSystem_[T]):
        def _construct(self, spring, axis_column, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._spring = spring
            self._column = np.asarray(axis_column, dtype=float)
            nv = self._column.size
            self.DeclareVectorInputPort("state", 2 * nv)
            self.DeclareVectorOutputPort("generalized_force", nv, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._spring, other._column, converter=converter)

        def _calc(self, context, output):
            x = self.get_input_port(0).Eval(context)
            ts = spring_torque(x[0], self._spring)
            # element by element: Drake probes feedthrough with symbolic Expressions, and a
            # float array times an Expression makes numpy warn
            output.SetFromVector(np.array([ts * float(c) for c in self._column]))

    return Impl


SpringForce = SpringForce_[None]  # the float instantiation
