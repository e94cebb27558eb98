<?xml version="1.0"?>
<!-- Linear one-dof arm (thesis ch. 4): one link, motor 1 with rotor inertia, no spring, no friction.
     Parameters: thesis Fig. 4.1/5.1/6.1, Table 4.1/6.2; I = 0.03 kg m^2 per MODEL.md.
     The arm moves in the horizontal plane: joint axes are z, gravity does no work. -->
<robot name="linear1" xmlns:drake="http://drake.mit.edu">
  <link name="base"/>
  <link name="link1">
    <!-- link 1: m1 = 0.6 kg, I1 = 0.03 kg m^2 at the com, l1 = 0.4 m, lg1 = 0.5 -->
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
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="3.9933000000000005" velocity="100"/>
  </joint>
  <transmission name="motor1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1">
      <drake:rotor_inertia value="3.35e-06"/>
      <drake:gear_ratio value="54.0"/>
    </actuator>
  </transmission>
</robot>
