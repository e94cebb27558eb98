"""The parameter records of an arm; the values live in arm files.

The three built-in arms are the shipped files ``resarm_drake/arms/files/*.yaml``
(``resarm_drake.arms.armfile``), from the thesis's tables: Table 4.1 / 6.2 (motors),
Fig. 4.1 / 5.1 / 6.1 (links), Table 5.1 / 6.1 (friction), Fig. A.1 (spring mechanism),
with the readings of ``docs/model.md`` where the extracted text is ambiguous (the link
inertias are 0.03 kg m^2; the tables print 0.3).

Every field carries its unit.  All values are immutable; build variants with
``dataclasses.replace``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True)
class LinkParams:
    """A uniform planar link rotating about z at its proximal end."""

    mass: float  # kg
    inertia_com: float  # kg m^2 about the centre of mass, z axis (docs/model.md)
    length: float  # m, joint to distal end
    com_ratio: float  # -, centre of mass at com_ratio * length from the joint

    def __post_init__(self):
        if self.mass <= 0 or self.inertia_com < 0 or self.length <= 0:
            raise ParameterError(f"non-physical link parameters: {self}")
        if not 0.0 <= self.com_ratio <= 1.0:
            raise ParameterError(f"com_ratio must lie in [0, 1], got {self.com_ratio}")

    @property
    def com_distance(self) -> float:
        """Distance from the joint to the centre of mass [m]."""
        return self.length * self.com_ratio


@dataclass(frozen=True)
class MotorParams:
    """A Maxon RE30 with gearbox (Table 4.1 / 6.2)."""

    gear_ratio: float  # -, includes the 3:1 belt stage of joint 1
    efficiency: float  # -, gearbox efficiency
    rotor_inertia: float  # kg m^2, at the motor shaft
    max_motor_torque: float  # Nm, at the motor shaft

    def __post_init__(self):
        if self.gear_ratio <= 0 or not 0 < self.efficiency <= 1:
            raise ParameterError(f"non-physical motor parameters: {self}")
        if self.rotor_inertia < 0 or self.max_motor_torque < 0:
            raise ParameterError(f"non-physical motor parameters: {self}")
        if self.max_motor_torque == 0 and (self.gear_ratio, self.efficiency,
                                           self.rotor_inertia) != (1.0, 1.0, 0.0):
            raise ParameterError("a joint without a motor is MotorParams.none() (no torque, "
                                 f"no rotor): {self}")

    @classmethod
    def none(cls) -> "MotorParams":
        """No motor: a passive joint (its torque fixed at zero, no rotor inertia)."""
        return cls(gear_ratio=1.0, efficiency=1.0, rotor_inertia=0.0, max_motor_torque=0.0)

    @property
    def passive(self) -> bool:
        """True for a joint that no motor drives."""
        return self.max_motor_torque == 0.0

    @property
    def max_torque(self) -> float:
        """Tmax = Tmotor * n * eta at the joint [Nm] (3.99 / 14.64 Nm)."""
        return self.max_motor_torque * self.gear_ratio * self.efficiency

    @property
    def reflected_inertia(self) -> float:
        """Ir * n^2, the rotor inertia seen at the joint [kg m^2]."""
        return self.rotor_inertia * self.gear_ratio**2


@dataclass(frozen=True)
class FrictionParams:
    """Coulomb + viscous friction on one motor axis (eq. 5.1-5.3)."""

    coulomb: float  # Nm, fc
    viscous: float  # Nm s/rad, fv

    def __post_init__(self):
        if self.coulomb < 0 or self.viscous < 0:
            raise ParameterError(f"friction coefficients must be >= 0: {self}")


@dataclass(frozen=True)
class SpringParams:
    """Parallel spring mechanism of Appendix A (Fig. A.1)."""

    r1: float  # m, radius of the large pulley
    r2: float  # m, radius of the small pulley
    ratio: float  # -, transfer ratio R between the pulleys
    dl: float  # m, distance between the pulleys
    d: float  # m, diameter of the axis
    k: float  # N/m, spring stiffness
    l0: float  # m, initial spring length
    f0: float  # N, pre-stress in the spring
    #: Nm, the largest torque the mechanism may put on joint 1 (its rated strength: the
    #: spring's force, the cable's and the pulleys'); None: none stated
    max_torque: float | None = None

    def __post_init__(self):
        if min(self.r1, self.r2, self.ratio, self.k) <= 0:
            raise ParameterError(f"non-physical spring parameters: {self}")


@dataclass(frozen=True)
class SpringTable:
    """A parallel spring given by its torque on motor axis 0 at evenly spaced angles (a
    measured spring, or one of another mechanism than Appendix A's).

    Between the angles the torque is the cubic Hermite interpolant whose slopes are the
    table's central differences (second order, one-sided at the ends); outside the table
    the end torques hold.  The arm's first joint limits must lie within the table.
    """

    angle_start: float  # rad, the first angle
    angle_step: float  # rad, the spacing of the angles
    torque: tuple  # Nm, the torque at each angle (at least 3)
    max_torque: float | None = None  # Nm, as SpringParams.max_torque

    def __post_init__(self):
        t = tuple(float(v) for v in self.torque)
        object.__setattr__(self, "torque", t)
        if len(t) < 3 or not all(math.isfinite(v) for v in t):
            raise ParameterError("a spring torque table needs at least 3 finite torques")
        if not (math.isfinite(self.angle_step) and self.angle_step > 0
                and math.isfinite(self.angle_start)):
            raise ParameterError("a spring torque table needs a finite first angle and a "
                                 "spacing > 0")

    @property
    def angle_end(self) -> float:
        """The last angle [rad]."""
        return self.angle_start + self.angle_step * (len(self.torque) - 1)

    @cached_property
    def slopes(self):
        """dTs/dtheta [Nm/rad] at the angles: the table's central differences (computed once:
        the plant's spring evaluates the table at every step)."""
        return np.gradient(np.asarray(self.torque), self.angle_step, edge_order=2)


@dataclass(frozen=True)
class ArmParams:
    """Everything that defines one arm model.

    The motors act on *motor axes*; the velocity of motor axis ``j`` is
    ``(motor_jacobian @ v)[j]`` with ``v`` the joint velocities.  Motor torque,
    friction and (on axis 0) the spring act on these axes, so their
    generalized force is ``motor_jacobian.T @ tau_axis``.  For the two-dof arm
    motor 2 sits at the base and drives the absolute angle of link 2
    (docs/model.md), so its axis velocity is ``w1 + w2``.
    """

    name: str  # "linear1", "ra1" or "ra2"
    urdf: str  # file name inside the package's urdf folder
    links: tuple[LinkParams, ...]  # proximal to distal
    motors: tuple[MotorParams, ...]  # one per motor axis
    friction: tuple[FrictionParams, ...]  # one per motor axis
    spring: SpringParams | SpringTable | None  # parallel spring on motor axis 0
    joint_limits: tuple[tuple[float, float], ...]  # rad
    velocity_limits: tuple[tuple[float, float], ...]  # rad/s, state bounds
    motor_jacobian: tuple[tuple[float, ...], ...]  # axis velocities = J v
    description: str = ""  # one line for help texts
    default_start: tuple[float, ...] = ()  # the pick location: angles [rad], speeds [rad/s]
    default_goal: tuple[float, ...] = ()  # the place location
    #: [m/s^2]: 0 for the thesis's horizontal arms; > 0 puts the arm's plane vertical,
    #: gravity along -y (link 1's angle from the horizontal x axis, counter-clockwise; link
    #: 2's relative to link 1)
    gravity: float = 0.0
    extra: dict = field(default_factory=dict, compare=False, hash=False)  # free notes

    def __post_init__(self):
        n = len(self.links)
        if not (len(self.motors) == len(self.friction) == len(self.joint_limits)
                == len(self.velocity_limits) == len(self.motor_jacobian) == n):
            raise ParameterError(f"arm {self.name}: per-dof tuples disagree in length")
        for lo, hi in self.joint_limits + self.velocity_limits:
            if not lo < hi:
                raise ParameterError(f"arm {self.name}: empty limit interval [{lo}, {hi}]")
        if not 0.0 <= self.gravity <= 100.0:
            raise ParameterError(f"arm {self.name}: gravity [m/s^2] must lie in [0, 100]")
        if all(m.passive for m in self.motors):
            raise ParameterError(f"arm {self.name}: no joint has a motor")
        if len(self.default_start) != 2 * n or len(self.default_goal) != 2 * n:
            raise ParameterError(f"arm {self.name}: default states must have {2 * n} values")

    @property
    def ndof(self) -> int:
        return len(self.links)

    @property
    def torque_limits(self) -> tuple[float, ...]:
        return tuple(m.max_torque for m in self.motors)


def link_capsules(params) -> list:
    """Per link: (capsule radius, start and end of its axis along the link's x) [m]: the
    links as sticks from joint to tip (thesis 6.4.2), of radius 1 mm."""
    out = []
    for link in params.links:
        rc = float(getattr(link, "collision_radius", 0.001))
        out.append((rc, rc, link.length - rc))
    return out
