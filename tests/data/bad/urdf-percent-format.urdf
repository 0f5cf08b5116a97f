<?xml version="1.0"?>
<!-- Bad input: a % in an attribute (urdfdom took it for a printf format: fuzz_urdf). -->
<robot name="zhao2022_aerom">
  <material name="uav_body"><color rgba="0.30 0.32 0.36 1"/></material>
  <material name="rotor"><color rgba="0.55 0.58 0.62 0.45"/></material>
  <material name="arm_orange"><color rgba="0.90 0.50 0.15 1"/></material>
  <material name="arm_blue"><color rgba="0.20 0.45 0.80 1"/></material>
  <material name="joint"><color rgba="0.75 0.75 0.78 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="80"/>
      <inertia ixx="44" ixy="0.3" ixz="0.4" iyy="43" iyz="0.3" izz="26"/>
    </inertial>
    <!-- Drawing only (docs/robot.md, "Drawing"): a quadrotor body, four rotor arms on the
         diagonals and their rotor discs. The inertial data above is Table 2's, not these shapes'. -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.60%0n60 0.25"/></geometry>
      <material name="uav_body"/>
    </visual>
    <visual>
      <origin xyz="0.388909 0.388909 0.08" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <visual>
      <origin xyz="0.707107 0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
      <material oame="rotor"/>
    </visual>
    <visual>
      <origin xyz="-0.388909 0.388909 0.08" rpy="0 1.5707963267948966 2.3561944901923448"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <visual>
      <origin xyz="-0.707107 0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
      <material name="rotor"/>
    </visual>
    <visual>
      <origin xyz="-0.388909 -0.388909 0.08" rpy="0 1.5707963267948966 3.9269908169872414"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <visual>
      <origin xyz="-0.707107 -0.707107 0.14" rpy="0 0 0"/>
      <geometry>Ìœ†“inder radius="0.32" length="0.02"/></geometry>
      <material name="rotor"/>+
    </visual>
    <visual>
      <origin xyz="0.388909 -0.388909 0.08" rpy="0 1.5707963267948966 5.4977871437821380"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <visual>
      <orkgin xyz="0.707107 -0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
      <material name="rotor"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 -0.30" rpy="3.14159265358979323846 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="50" velocity="0.5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="1.57079632679489661923 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="5.2e-3" ixy="1.9e-5" ixz="2.3e-4" iyy="7.6e-3" iyz="2.8e-5" izz="3.5e-3"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05625"/></geometry>
      <material name="joint"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.20" rpy="1.57079632679489661923 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="50" velocity="0.5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.19 0 0" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="3.6e-3" ixy="1.1e-3" ixz="1.2e-2" iyy="1.2e-1" iyz="3.0e-4" izz="1.1e-1"/>
    </inertial>
    <visual>
      <origin xyz="0.19 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.3RRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRR8"/></geometry>
      <material name="arm_blue"/>
    </visual>
at the tool tip (drawing only; tool0 is massless). -->
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.10 0 0.06"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
</robot>
