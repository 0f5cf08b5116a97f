<?xml version="1.0"?>
<robot name="random17057">
  <link name="body">
    <inertial><origin xyz="0.0302989 0.0195715 0.0366466" rpy="-0.323347 -0.161686 0.485526"/><mass value="1.5"/>
      <inertia ixx="0.0659049" ixy="0" ixz="0" iyy="0.056879" iyz="0" izz="0.0676253"/></inertial>
    <collision><geometry><box size="0.3 0.3 0.1"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="body"/><child link="l1"/>
    <origin xyz="0.03355 0.0409 -0.15" rpy="0 0 0"/><axis xyz="-0.450988 -0.043855 -0.891452"/><limit lower="-2.29451" upper="2.29451" effort="20" velocity="1.0"/></joint>
  <link name="l1"><inertial><origin xyz="0 0 -0.1058" rpy="-0.129367 -0.262751 0.182811"/><mass value="0.31111"/>
    <inertia ixx="0.00178292" ixy="0" ixz="0" iyy="0.00171433" iyz="0" izz="0.00134088"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.04513 0.03369 -0.2116" rpy="-0.310613 -0.278156 -0.400856"/><axis xyz="0.239795 -0.939419 0.24493"/><limit lower="-3.07811" upper="3.07811" effort="20" velocity="1.0"/></joint>
  <link name="l2"><inertial><origin xyz="0 0 -0.1058" rpy="0.147826 -0.101454 0.262073"/><mass value="0.42217"/>
    <inertia ixx="0.00212482" ixy="0" ixz="0" iyy="0.00229593" iyz="0" izz="0.0025753"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.02622 0.03798 -0.2116" rpy="0.305025 0.097041 0.448765"/><axis xyz="-0.423344 0.625093 -0.655773"/><limit lower="-2.2462" upper="2.2462" effort="20" velocity="1.0"/></joint>
  <link name="l3"><inertial><origin xyz="0 0 -0.1058" rpy="0.0290408 -0.0156177 0.0931761"/><mass value="0.36155"/>
    <inertia ixx="0.00112523" ixy="0" ixz="0" iyy="0.000833171" iyz="0" izz="0.00139342"/></inertial></link>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/>
    <origin xyz="-0.04554 -0.0009001 -0.2116" rpy="0 0 0"/><axis xyz="0 0 1"/><limit effort="20" velocity="1.0"/></joint>
  <link name="l4"><inertial><origin xyz="0 0 -0.1058" rpy="-0.202328 -0.127821 0.0398808"/><mass value="0.45938"/>
    <inertia ixx="0.00133639" ixy="0" ixz="0" iyy="0.00162536" iyz="0" izz="0.00161606"/></inertial></link>
  <joint name="j5" type="continuous"><parent link="l4"/><child link="l5"/>
    <origin xyz="0.003019 -0.02746 -0.2116" rpy="0.431791 -0.238703 -0.580487"/><axis xyz="0 0 -1"/><limit effort="20" velocity="1.0"/></joint>
  <link name="l5"><inertial><origin xyz="0 0 -0.1058" rpy="-0.137727 -0.272364 -0.0489427"/><mass value="0.49129"/>
    <inertia ixx="0.000639139" ixy="0" ixz="0" iyy="0.000624743" iyz="0" izz="0.000921663"/></inertial></link>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/>
    <origin xyz="-0.02287 -0.03465 -0.2116" rpy="0.37351 0.085323 -0.0687353"/><axis xyz="0.54766 -0.423167 0.721802"/><limit lower="-3.04184" upper="3.04184" effort="20" velocity="1.0"/></joint>
  <link name="l6"><inertial><origin xyz="0 0 -0.1058" rpy="-0.119899 -0.0533408 -0.211393"/><mass value="0.53146"/>
    <inertia ixx="0.00275792" ixy="0" ixz="0" iyy="0.00201108" iyz="0" izz="0.00250775"/></inertial></link>
  <joint name="tool_joint" type="fixed"><parent link="l6"/><child link="tool"/><origin xyz="0 0 -0.1058"/></joint>
  <link name="tool"/>
</robot>
