<?xml version="1.0"?>
<robot name="odd6">
  <!-- A robot no example resembles, for tests/independent_physics.py: a 4 kg body whose
       inertial frame is offset and turned, a fixed battery merged into it, a 6-joint arm with
       turned joint origins, turned inertial frames with products of inertia, axes that are not
       unit (0 2 2) or not coordinate axes, a negative axis, a continuous joint, a camera fixed
       mid-chain, and a tool frame. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0.012 -0.021 0.034" rpy="0.1 -0.2 0.3"/>
      <mass value="4.0"/>
      <inertia ixx="0.061" ixy="0.004" ixz="-0.003" iyy="0.072" iyz="0.002" izz="0.11"/>
    </inertial>
    <collision><geometry><box size="0.5 0.5 0.12"/></geometry></collision>
  </link>
  <link name="battery">
    <inertial>
      <origin xyz="0.02 0.01 -0.01" rpy="0.4 0.1 -0.2"/>
      <mass value="0.8"/>
      <inertia ixx="0.0012" ixy="0.0001" ixz="0" iyy="0.0021" iyz="-0.0002" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="battery_mount" type="fixed">
    <parent link="base_link"/><child link="battery"/>
    <origin xyz="-0.05 0.03 0.09" rpy="0.2 0.3 -0.5"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0 0.01 0.05" rpy="0.3 0 0.1"/><mass value="0.4"/>
      <inertia ixx="0.0011" ixy="0.0001" ixz="0.00005" iyy="0.0009" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="l1"/>
    <origin xyz="0.03 -0.02 -0.08" rpy="3.14159265358979 0 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="1.5" effort="20"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.12 0 0.01" rpy="0 0.2 0"/><mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0.0001" iyy="0.0031" iyz="0" izz="0.0030"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.1" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 2 2"/>
    <limit lower="-2.0" upper="2.0" velocity="1.5" effort="20"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0.1 0.0 0" rpy="0 0 0"/><mass value="0.35"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.0016"/></inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.25 0 0" rpy="0 0 -0.7"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-2.5" upper="2.5" velocity="1.5" effort="10"/>
  </joint>
  <link name="camera">
    <inertial><origin xyz="0.01 0.0 0.02" rpy="0 0.5 0"/><mass value="0.15"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00008" iyz="0" izz="0.00006"/></inertial>
  </link>
  <joint name="cam_mount" type="fixed">
    <parent link="l3"/><child link="camera"/>
    <origin xyz="0.1 0.04 0.0" rpy="0 -0.3 1.2"/>
  </joint>
  <link name="l4">
    <inertial><origin xyz="0 0 0.06" rpy="0 0 0"/><mass value="0.25"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="j4" type="continuous">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.2 0 0" rpy="0 1.5707963267949 0"/>
    <axis xyz="0 0 1"/>
    <limit velocity="2.0" effort="5"/>
  </joint>
  <link name="l5">
    <inertial><origin xyz="0.03 0.02 0.05" rpy="0.1 0.2 0.3"/><mass value="0.2"/>
      <inertia ixx="0.00021" ixy="0.00001" ixz="0" iyy="0.00025" iyz="0.00002" izz="0.00009"/></inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="0 0 0.12" rpy="0 0 0.5"/>
    <axis xyz="0.3 -0.4 0.8660254"/>
    <limit lower="-1.8" upper="1.8" velocity="2.0" effort="5"/>
  </joint>
  <link name="l6">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="l5"/><child link="l6"/>
    <origin xyz="0.02 0 0.1" rpy="-0.3 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="2.5" velocity="2.0" effort="5"/>
  </joint>
  <link name="tool0"/>
  <joint name="tool_joint" type="fixed">
    <parent link="l6"/><child link="tool0"/>
    <origin xyz="0 0.01 0.09" rpy="0.2 0 0"/>
  </joint>
</robot>
