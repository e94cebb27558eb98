<?xml version="1.0"?>
<!-- Two-dof Resonating Arm (thesis ch. 6, reading of MODEL.md). Motor 2 sits at the base and drives the
     absolute angle of link 2 through a belt, so its reflected rotor inertia Ir*n2^2 = 0.1313 kg m^2 turns with
     link 2's absolute angle: it is added to link 2's own izz (0.03 + 0.13133), which is exactly its kinetic
     energy. Drake's per-joint drake:rotor_inertia would add it to the relative elbow coordinate only, which
     is wrong for this transmission; so actuator 2 carries the gear ratio with zero rotor inertia.
     Motor torques map to generalized forces through the motor Jacobian [[1,0],[1,1]] (resarm_drake).
     Parameters: thesis Fig. 4.1/5.1/6.1, Table 4.1/6.2; I = 0.03 kg m^2 per MODEL.md.
     The arm moves in the horizontal plane: joint axes are z, gravity does no work. -->
<robot name="ra2" xmlns:drake="http://drake.mit.edu">
  <link name="base"/>
  <link name="link1">
    <!-- upper arm: m1 = 0.6 kg, I1 = 0.03 kg m^2, l1 = 0.4 m, lg1 = 0.5 -->
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.4"/></geometry>
    </visual>
    <collision>
      <!-- the link as a stick from joint to tip (thesis 6.4.2); capsule axis along the link, 0.398 m + two 0.001 m caps = 0.4 m -->
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.001" length="0.398"/></geometry>
    </collision>
  </link>
  <link name="link2">
    <!-- lower arm: m2 = 0.6 kg, izz = I2 + Ir*n2^2 = 0.03 + 0.13133340000000002, l2 = 0.4 m, lg2 = 0.5 -->
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.16133340000000002" iyz="0" izz="0.16133340000000002"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.4"/></geometry>
    </visual>
    <collision>
      <!-- the link as a stick from joint to tip (thesis 6.4.2); capsule axis along the link, 0.398 m + two 0.001 m caps = 0.4 m -->
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.001" length="0.398"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="3.9933000000000005" velocity="100"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2689280275926285" upper="2.2689280275926285" effort="14.642100000000001" velocity="100"/>
  </joint>
  <transmission name="motor1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1">
      <drake:rotor_inertia value="3.35e-06"/>
      <drake:gear_ratio value="54.0"/>
    </actuator>
  </transmission>
  <transmission name="motor2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor2">
      <drake:rotor_inertia value="0.0"/>
      <drake:gear_ratio value="198.0"/>
    </actuator>
  </transmission>
</robot>
