# Dynobench's acrobot_v0 (github quimortiz/dynobench, include/dynobench/acrobot.hpp):
# two uniform rods of 1 kg and 1 m in a vertical plane, the shoulder passive, one motor at
# the elbow (|u| <= 10 Nm on the relative angle), |speeds| <= 8 rad/s, no limits on the angles;
# the inertias about the pivots 0.33333 kg m^2 as models/acrobot_v0.yaml gives them (not 1/3).
# Angles: Dynobench measures q1 from straight down, this file (as every arm file) from the
# horizontal x axis: theta1 = q1 - pi/2, theta2 = q2.  Units as in ra2.yaml.
name: acrobot_v0
description: Dynobench's acrobot (passive shoulder, elbow motor, vertical)
links:
- {mass: 1.0, inertia_com: 0.08333, length: 1.0, com_ratio: 0.5}
- {mass: 1.0, inertia_com: 0.08333, length: 1.0, com_ratio: 0.5}
motors:
- null
- {gear_ratio: 1.0, efficiency: 1.0, rotor_inertia: 0.0, max_motor_torque: 10.0}
friction:
- {coulomb: 0.0, viscous: 0.0}
- {coulomb: 0.0, viscous: 0.0}
spring: null
joint_limits: [null, null]
velocity_limits:
- [-8.0, 8.0]
- [-8.0, 8.0]
motor_jacobian:
- [1.0, 0.0]
- [0.0, 1.0]
default_start: [-1.5707963267948966, 0.0, 0.0, 0.0]
default_goal: [1.5707963267948966, 0.0, 0.0, 0.0]
gravity: 9.81
