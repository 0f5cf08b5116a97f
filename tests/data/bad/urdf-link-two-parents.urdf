<?xml version="1.0"?>
<!-- A loop of fixed joints (b -> c -> b): link b is the child of j1 and of j3. urdfdom accepts
     it; without the check the walk down the tree from the root never ended (a stack overflow). -->
<robot name="loop">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"/>
  <link name="c"/>
  <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
  <joint name="j3" type="fixed"><parent link="c"/><child link="b"/></joint>
</robot>
