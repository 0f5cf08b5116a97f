<?xml version="1.0"?>
<!-- The least AEROM: a 1.2 kg body swinging a 0.3 kg boom about one joint. Its two bodies are
     neighbours, so it has no pair that can collide (tests/data/bad/case-collision-no-pairs.yaml). -->
<robot name="one_joint">
  <link name="body"><inertial><mass value="1.2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.02"/></inertial>
    <collision><geometry><box size="0.3 0.3 0.08"/></geometry></collision></link>
  <link name="boom"><inertial><origin xyz="0.15 0 0"/><mass value="0.3"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="2.3e-3" iyz="0" izz="2.3e-3"/></inertial></link>
  <joint name="swing" type="revolute"><parent link="body"/><child link="boom"/><origin xyz="0 0 -0.06"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="2" velocity="1"/></joint>
</robot>
