<?xml version="1.0"?>
<!-- Two fixed joints 1e308 m out each, then the arm's joint: every origin is finite, but the
     joint's placement in the base frame, composed over them, is inf. Without the check the robot
     loaded under "no findings" and put the system CoM at (inf, nan, nan). -->
<robot name="origin-overflow">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="e"/>
  <link name="f"/>
  <link name="d"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="je" type="fixed"><origin xyz="1e308 0 0"/><parent link="a"/><child link="e"/></joint>
  <joint name="jf" type="fixed"><origin xyz="1e308 0 0"/><parent link="e"/><child link="f"/></joint>
  <joint name="j0" type="revolute"><parent link="f"/><child link="d"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>
