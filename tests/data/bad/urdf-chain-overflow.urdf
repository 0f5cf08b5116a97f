<?xml version="1.0"?>
<!-- Two revolute joints 1e308 m out each: every placement is finite, but the chain reaches past
     a double. Without the check the robot loaded under "no findings" and put the system CoM at
     (inf, 0, 0) m. -->
<robot name="chain-overflow">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="d"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="g"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j0" type="revolute"><origin xyz="1e308 0 0"/><parent link="a"/><child link="d"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="j1" type="revolute"><origin xyz="1e308 0 0"/><parent link="d"/><child link="g"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>
