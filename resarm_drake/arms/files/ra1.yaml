# The one-dof Resonating Arm of thesis ch. 5: spring and friction on joint 1.
# Units: links mass kg, inertia_com kg m^2 (about the centre of mass), length m, com_ratio -;
# motors gear_ratio -, efficiency -, rotor_inertia kg m^2 (at the shaft), max_motor_torque Nm;
# friction coulomb Nm, viscous Nm s/rad (motor axes); spring (Appendix A) r1, r2, dl, d, l0 m,
# ratio -, k N/m, f0 N; joint_limits rad; velocity_limits rad/s; states angles rad then speeds rad/s.
name: ra1
description: one-dof Resonating Arm with parallel spring and friction (thesis ch. 5)
links:
- {mass: 0.6, inertia_com: 0.03, length: 0.4, com_ratio: 0.5}
motors:
- {gear_ratio: 54.0, efficiency: 0.87, rotor_inertia: 3.35e-06, max_motor_torque: 0.085}
friction:
- {coulomb: 0.4793, viscous: 0.0003}
spring: {r1: 0.105, r2: 0.02, ratio: 5.4, dl: 0.1, d: 0.005, k: 150.0, l0: 0.1, f0: 6.0}
joint_limits:
- [-1.0471975511965976, 1.0471975511965976]
velocity_limits:
- [-12.5, 12.5]
motor_jacobian:
- [1.0]
default_start: [-0.88, 0.0]
default_goal: [0.88, 0.0]
urdf: ra1.urdf
