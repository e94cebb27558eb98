<?xml version="1.0"?>
<package format="2">
  <name>resarm_drake</name>
  <version>0.1.0</version>
  <description>URDF models of the linear one-dof arm and the one- and two-dof Resonating Arm.</description>
  <maintainer email="resarm@example.invalid">resarm_drake developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
