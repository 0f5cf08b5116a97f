<?xml version="1.0"?>
<!-- A quadrotor as simulators describe one: four spinning rotors (continuous joints on the base),
     a 2-joint arm and a gripper whose two fingers slide (prismatic, one a mimic of the other).
     aerom models one serial arm: the rotors and fingers are locked (tests/test_kinematics.cpp). -->
<robot name="quad_rotors_gripper">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.01"/><mass value="1.5"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.05"/></inertial>
    <collision><geometry><box size="0.25 0.25 0.08"/></geometry></collision>
  </link>
  <link name="rotor_0">
    <inertial><mass value="0.02"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="4e-5"/></inertial>
    <collision><geometry><cylinder radius="0.12" length="0.01"/></geometry></collision>
  </link>
  <joint name="rotor_0_joint" type="continuous"><parent link="base_link"/><child link="rotor_0"/>
    <origin xyz="0.176777 0.176777 0.05"/><axis xyz="0 0 1"/></joint>
  <link name="rotor_1">
    <inertial><mass value="0.02"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="4e-5"/></inertial>
    <collision><geometry><cylinder radius="0.12" length="0.01"/></geometry></collision>
  </link>
  <joint name="rotor_1_joint" type="continuous"><parent link="base_link"/><child link="rotor_1"/>
    <origin xyz="-0.176777 0.176777 0.05"/><axis xyz="0 0 -1"/></joint>
  <link name="rotor_2">
    <inertial><mass value="0.02"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="4e-5"/></inertial>
    <collision><geometry><cylinder radius="0.12" length="0.01"/></geometry></collision>
  </link>
  <joint name="rotor_2_joint" type="continuous"><parent link="base_link"/><child link="rotor_2"/>
    <origin xyz="-0.176777 -0.176777 0.05"/><axis xyz="0 0 1"/></joint>
  <link name="rotor_3">
    <inertial><mass value="0.02"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="4e-5"/></inertial>
    <collision><geometry><cylinder radius="0.12" length="0.01"/></geometry></collision>
  </link>
  <joint name="rotor_3_joint" type="continuous"><parent link="base_link"/><child link="rotor_3"/>
    <origin xyz="0.176777 -0.176777 0.05"/><axis xyz="0 0 -1"/></joint>
  <link name="arm_1">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.1"/>
      <inertia ixx="2e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="5e-5"/></inertial>
  </link>
  <joint name="arm_1_joint" type="revolute"><parent link="base_link"/><child link="arm_1"/>
    <origin xyz="0 0 -0.06"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="2" velocity="2"/></joint>
  <link name="arm_2">
    <inertial><origin xyz="0.08 0 0"/><mass value="0.08"/>
      <inertia ixx="5e-5" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="2e-4"/></inertial>
  </link>
  <joint name="arm_2_joint" type="revolute"><parent link="arm_1"/><child link="arm_2"/>
    <origin xyz="0 0 -0.12"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="2" velocity="2"/></joint>
  <link name="palm">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="palm_joint" type="fixed"><parent link="arm_2"/><child link="palm"/><origin xyz="0.16 0 0"/></joint>
  <link name="finger_left">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <joint name="finger_left_joint" type="prismatic"><parent link="palm"/><child link="finger_left"/>
    <origin xyz="0.03 0.02 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.02" effort="5" velocity="0.1"/></joint>
  <link name="finger_right">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <joint name="finger_right_joint" type="prismatic"><parent link="palm"/><child link="finger_right"/>
    <origin xyz="0.03 -0.02 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.02" effort="5" velocity="0.1"/>
    <mimic joint="finger_left_joint"/></joint>
  <link name="tool0"/>
  <joint name="tool0_joint" type="fixed"><parent link="palm"/><child link="tool0"/><origin xyz="0.05 0 0"/></joint>
</robot>
