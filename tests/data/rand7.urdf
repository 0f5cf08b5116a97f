<?xml version="1.0"?>
<!-- rand7: a generated robot (a random 7-joint arm, three joints continuous, axes general or about a coordinate axis, on an
     8 kg body with an offset and rotated inertial frame), from the robustness campaign of
     docs/refine.md ("Reach starts"). Units: metres, kilograms, radians. -->
<robot name="rand7">
  <link name="base">
    <inertial><origin xyz="0.0252802 -0.0197494 -0.0341137" rpy="0.197302 0.292315 0.229681"/><mass value="8"/>
      <inertia ixx="0.180176" ixy="0" ixz="0" iyy="0.306668" iyz="0" izz="0.186497"/></inertial>
    <collision><geometry><box size="0.3 0.3 0.1"/></geometry></collision>
  </link>
  <joint name="j1" type="continuous">
    <parent link="base"/><child link="l1"/>
    <origin xyz="-0.008386 0.03812 -0.15" rpy="-0.199596 -0.306715 0.353703"/>
    <axis xyz="-0.170451 0.127226 0.977118"/>
    <limit effort="20" velocity="1.0"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0 0 -0.08602" rpy="-0.200081 0.104816 0.273422"/><mass value="0.46231"/>
      <inertia ixx="0.000411228" ixy="0" ixz="0" iyy="0.000358619" iyz="0" izz="0.000405148"/></inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.009727 0.01646 -0.172" rpy="0 0 0"/>
    <axis xyz="0.540057 0.611449 -0.578333"/>
    <limit effort="20" velocity="1.0"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0 0 -0.08602" rpy="-0.14141 0.289373 0.177121"/><mass value="1.1829"/>
      <inertia ixx="0.00331645" ixy="0" ixz="0" iyy="0.00297256" iyz="0" izz="0.0019839"/></inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.03857 0.02153 -0.172" rpy="0 0 0"/>
    <axis xyz="-0.538576 0.808026 0.23881"/>
    <limit lower="-2.67913" upper="2.67913" effort="20" velocity="1.0"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0 0 -0.08602" rpy="0.0931023 -0.0172567 0.0507382"/><mass value="1.0604"/>
      <inertia ixx="0.00273083" ixy="0" ixz="0" iyy="0.00359773" iyz="0" izz="0.00265657"/></inertial>
  </link>
  <joint name="j4" type="continuous">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.00551 -0.04311 -0.172" rpy="0.52394 0.583972 -0.136238"/>
    <axis xyz="0 0 -1"/>
    <limit effort="20" velocity="1.0"/>
  </joint>
  <link name="l4">
    <inertial><origin xyz="0 0 -0.08602" rpy="-0.0667632 -0.134725 0.232244"/><mass value="1.1457"/>
      <inertia ixx="0.00440505" ixy="0" ixz="0" iyy="0.0039593" iyz="0" izz="0.00392406"/></inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="-0.04381 0.03386 -0.172" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.12765" upper="2.12765" effort="20" velocity="1.0"/>
  </joint>
  <link name="l5">
    <inertial><origin xyz="0 0 -0.08602" rpy="0.0789916 0.0525154 0.0170178"/><mass value="0.50254"/>
      <inertia ixx="0.000817337" ixy="0" ixz="0" iyy="0.00037085" iyz="0" izz="0.000960488"/></inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="l5"/><child link="l6"/>
    <origin xyz="0.02518 -0.002198 -0.172" rpy="0 0 0"/>
    <axis xyz="0.395569 0.183141 0.899992"/>
    <limit lower="-1.31119" upper="1.31119" effort="20" velocity="1.0"/>
  </joint>
  <link name="l6">
    <inertial><origin xyz="0 0 -0.08602" rpy="-0.2249 -0.22017 0.203859"/><mass value="0.81545"/>
      <inertia ixx="0.00266011" ixy="0" ixz="0" iyy="0.00355105" iyz="0" izz="0.00224448"/></inertial>
  </link>
  <joint name="j7" type="revolute">
    <parent link="l6"/><child link="l7"/>
    <origin xyz="0.04159 -0.03033 -0.172" rpy="-0.535487 0.366337 0.597072"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.33372" upper="1.33372" effort="20" velocity="1.0"/>
  </joint>
  <link name="l7">
    <inertial><origin xyz="0 0 -0.08602" rpy="-0.0922904 -0.193767 0.269363"/><mass value="0.092391"/>
      <inertia ixx="0.000246896" ixy="0" ixz="0" iyy="0.000266466" iyz="0" izz="0.00010931"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed"><parent link="l7"/><child link="tool"/><origin xyz="0 0 -0.08602"/></joint>
  <link name="tool"/>
</robot>
