<?xml version="1.0"?>
<!--
  The AEROM of Zhao et al., Appl. Sci. 2022, 12, 10892 (Section 5.1, Table 2): an 80 kg UAV base
  carrying a 6-DOF arm under it.

  From the paper, exactly as printed: every mass and every inertia entry of Table 2, and the link
  lengths 0.2, 0.38, 0.25, 0.32, 0.25, 0.40 m.
  Our choice (the paper gives none of it; see docs/robot.md): the joint axes, the D-H angles and
  the mount point. Standard D-H table (theta_i = q_i, no offsets):
      i   d_i (m)  a_i (m)  alpha_i
      1   0.20     0        +90 deg     shoulder yaw, link 1 along the yaw axis
      2   0        0.38     0           shoulder pitch, upper arm
      3   0        0.25     -90 deg     elbow pitch, elbow offset
      4   0.32     0        +90 deg     forearm roll
      5   0        0.25     -90 deg     wrist pitch, wrist offset
      6   0.40     0        0           tool roll
  D-H frame 0 (joint 1) sits 0.30 m below the base CoM with z0 pointing down (x0 forward along
  the base x axis). At q = 0 the arm hangs as a staircase: link 1 down, links 2-3 forward, link 4
  down, link 5 forward, link 6 down; the tool tip is at (0.88, 0, -1.22) m in the base frame.
  URDF link frame i is D-H frame i-1 turned by q_i about z_(i-1) (the joint frame); link i spans
  (0,0,0) -> (a_i, 0, d_i) in it, with its CoM at mid-length. Table 2's inertias are taken about
  each link's CoM in axes parallel to the paper's D-H frame Sigma_i, hence inertial rpy =
  (alpha_i, 0, 0). Table 2's products of inertia are taken as the off-diagonal entries of the
  inertia tensor (the URDF convention, ixy = -integral of x*y dm), with the printed (positive) sign.
  Links 2, 4 and 5 violate the triangle inequality of principal moments (Table 2 as printed);
  `aerom robot` warns about it and `--strict` refuses the file.
-->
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
    <!-- Drawing and collision geometry (docs/robot.md, "Drawing", docs/collision.md): a quadrotor
         body, four rotor arms on the diagonals and their rotor discs; each <collision> repeats its
         <visual>. The inertial data above is Table 2's, not these shapes'. -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.60 0.60 0.25"/></geometry>
      <material name="uav_body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.60 0.60 0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.388909 0.388909 0.08" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <collision>
      <origin xyz="0.388909 0.388909 0.08" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.707107 0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
      <material name="rotor"/>
    </visual>
    <collision>
      <origin xyz="0.707107 0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.388909 0.388909 0.08" rpy="0 1.5707963267948966 2.3561944901923448"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <collision>
      <origin xyz="-0.388909 0.388909 0.08" rpy="0 1.5707963267948966 2.3561944901923448"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.707107 0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
      <material name="rotor"/>
    </visual>
    <collision>
      <origin xyz="-0.707107 0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.388909 -0.388909 0.08" rpy="0 1.5707963267948966 3.9269908169872414"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <collision>
      <origin xyz="-0.388909 -0.388909 0.08" rpy="0 1.5707963267948966 3.9269908169872414"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.707107 -0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
      <material name="rotor"/>
    </visual>
    <collision>
      <origin xyz="-0.707107 -0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.388909 -0.388909 0.08" rpy="0 1.5707963267948966 5.4977871437821380"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
      <material name="uav_body"/>
    </visual>
    <collision>
      <origin xyz="0.388909 -0.388909 0.08" rpy="0 1.5707963267948966 5.4977871437821380"/>
      <geometry><cylinder radius="0.03" length="0.90"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.707107 -0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
      <material name="rotor"/>
    </visual>
    <collision>
      <origin xyz="0.707107 -0.707107 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.32" length="0.02"/></geometry>
    </collision>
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
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05625"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05625"/></geometry>
    </collision>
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
      <geometry><cylinder radius="0.04" length="0.38"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0.19 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.38"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.38 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="50" velocity="0.5"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.125 0 0" rpy="-1.57079632679489661923 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="9.1e-3" ixy="3.1e-5" ixz="1.2e-3" iyy="1.1e-2" iyz="8.1e-5" izz="2.5e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.25"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04375"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04375"/></geometry>
    </collision>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.25 0 0" rpy="-1.57079632679489661923 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="50" velocity="0.5"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.16" rpy="1.57079632679489661923 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="5.4e-2" ixy="5.6e-4" ixz="7.4e-4" iyy="4.5e-2" iyz="0.1e-2" izz="0.1e-2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.32"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.32"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04375"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04375"/></geometry>
    </collision>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.32" rpy="1.57079632679489661923 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="50" velocity="0.5"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.125 0 0" rpy="-1.57079632679489661923 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.1e-2" ixy="3.1e-5" ixz="8.1e-5" iyy="9.1e-3" iyz="1.2e-4" izz="2.5e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.25"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0375"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0375"/></geometry>
    </collision>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.25 0 0" rpy="-1.57079632679489661923 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="50" velocity="0.5"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.20" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="2.0e-2" ixy="2.0e-3" ixz="1.4e-3" iyy="2.3e-2" iyz="3.2e-3" izz="1.0e-2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.4"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.4"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0375"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0375"/></geometry>
    </collision>
  </link>

  <!-- Tool tip: the end of link 6, the paper's Sigma_e (parallel to Sigma_6). -->
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.40" rpy="0 0 0"/>
  </joint>
  <link name="tool0">
    <!-- A gripper at the tool tip (drawn and collision-checked; tool0 is massless). -->
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.10 0.10 0.06"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.10 0.10 0.06"/></geometry>
    </collision>
  </link>
</robot>
