<?xml version="1.0"?>
<!-- hex3.urdf with a negative effort rating on joint j3: refused, naming the joint. -->
<robot name="hex3">
  <link name="body">
    <inertial><origin xyz="0.01 -0.02 0.03" rpy="0 0 0"/><mass value="1.6"/>
      <inertia ixx="0.021" ixy="0.001" ixz="0" iyy="0.024" iyz="0.0005" izz="0.04"/></inertial>
    <collision><geometry><box size="0.3 0.3 0.1"/></geometry></collision>
  </link>
  <link name="l1">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/></inertial>
    <collision><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="0.12"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/></inertial>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry></collision>
  </link>
  <link name="l3">
    <inertial><origin xyz="0.08 0 0" rpy="0 0 0"/><mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/></inertial>
    <collision><origin xyz="0.08 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="body"/><child link="l1"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="5" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="5" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 0.6 0.8"/><limit lower="-2" upper="2" effort="-5" velocity="2"/></joint>
  <joint name="jt" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0.16 0 0"/></joint>
</robot>
