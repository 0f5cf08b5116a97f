<?xml version="1.0"?>
<robot name="hexa_arm4">
  <!-- A 4 kg multirotor body with a 4-joint arm on a mount turned upside down by a fixed joint: a
       continuous first joint, an axis given unnormalized (0 0 2), one off the coordinate axes
       (0.6 0 0.8), joint origins turned. The tests plan it where the paper robot is never tried:
       a 10 deg re-orientation at degree 16 over T = 1e5 s (Planning.ALostContinuationFallsBackToAProjection). -->
  <link name="body">
    <inertial><origin xyz="0 0 0.02"/><mass value="4.0"/><inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.11"/></inertial>
  </link>
  <link name="mount"><inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="mount_fixed" type="fixed"><parent link="body"/><child link="mount"/><origin xyz="0.05 0 -0.08" rpy="3.14159265 0 0"/></joint>
  <link name="l1"><inertial><origin xyz="0 0 0.05"/><mass value="0.4"/><inertia ixx="4e-4" ixy="0" ixz="0" iyy="4e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="mount"/><child link="l1"/><origin xyz="0 0 0.02"/><axis xyz="0 0 1"/></joint>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="0.3"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.1" rpy="1.5708 0 0"/><axis xyz="0 0 2"/><limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
  <link name="l3"><inertial><origin xyz="0.08 0 0"/><mass value="0.2"/><inertia ixx="5e-5" ixy="0" ixz="0" iyy="4e-4" iyz="0" izz="4e-4"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.2 0 0" rpy="0 0 0.3"/><axis xyz="0.6 0 0.8"/><limit lower="-2.5" upper="2.5" effort="3" velocity="1.5"/></joint>
  <link name="l4"><inertial><origin xyz="0.03 0 0"/><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.16 0 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="2"/></joint>
  <link name="tip"/>
  <joint name="tip_fixed" type="fixed"><parent link="l4"/><child link="tip"/><origin xyz="0.06 0 0"/></joint>
</robot>
