<?xml version="1.0"?>
<!-- Every number is finite, but link b, fixed 1e200 m out from link d, makes the parallel-axis
     term of the merged body overflow: without the check the inertia was inf and NaN while
     `aerom robot` said "no findings". -->
<robot name="merge-overflow">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="d"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="2"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j0" type="revolute"><parent link="a"/><child link="d"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="j1" type="fixed"><origin xyz="1e200 0 0"/><parent link="d"/><child link="b"/></joint>
</robot>
