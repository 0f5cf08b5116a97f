<?xml version="1.0"?>
<!-- A robot aerom was not tuned on (bench/quad7/quad7-ee.yaml plans it): a 3 kg quadrotor body carrying a
     7-joint arm of 0.08-0.2 kg links (1.14 kg of arm), joint 4 about a general axis (0, 0.6, 0.8),
     joint 6 continuous, joint 7 about (1, 1, 0)/sqrt 2, every other joint origin rotated, a fixed
     link (a 50 g sphere) merged into link 4, collision cylinders on the links and a box on the body.
     Metres, kilograms, radians. -->
<robot name="quad7">
<link name="base"><inertial><origin xyz="0 0 0"/><mass value="3.0"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.05"/></inertial>
<visual><geometry><box size="0.4 0.4 0.08"/></geometry></visual><collision><geometry><box size="0.4 0.4 0.08"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 -0.06" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="5" velocity="2"/></joint>
<link name="l1"><inertial><origin xyz="0 0 -0.04"/><mass value="0.08"/><inertia ixx="4.26667e-05" ixy="0" ixz="0" iyy="4.26667e-05" iyz="0" izz="3.2e-05"/></inertial><collision><origin xyz="0 0 -0.04"/><geometry><cylinder radius="0.015" length="0.0640"/></geometry></collision></link>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 -0.12" rpy="0.3 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="5" velocity="2"/></joint>
<link name="l2"><inertial><origin xyz="0 0 -0.06"/><mass value="0.1"/><inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.00012" iyz="0" izz="4e-05"/></inertial><collision><origin xyz="0 0 -0.06"/><geometry><cylinder radius="0.015" length="0.0960"/></geometry></collision></link>
<joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 -0.12" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-2.5" upper="2.5" effort="5" velocity="2"/></joint>
<link name="l3"><inertial><origin xyz="0 0 -0.06"/><mass value="0.12"/><inertia ixx="0.000144" ixy="0" ixz="0" iyy="0.000144" iyz="0" izz="4.8e-05"/></inertial><collision><origin xyz="0 0 -0.06"/><geometry><cylinder radius="0.015" length="0.0960"/></geometry></collision></link>
<joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0 0 -0.12" rpy="0.3 0 0.2"/><axis xyz="0 0.6 0.8"/><limit lower="-2.5" upper="2.5" effort="5" velocity="2"/></joint>
<link name="l4"><inertial><origin xyz="0 0 -0.06"/><mass value="0.14"/><inertia ixx="0.000168" ixy="0" ixz="0" iyy="0.000168" iyz="0" izz="5.6e-05"/></inertial><collision><origin xyz="0 0 -0.06"/><geometry><cylinder radius="0.015" length="0.0960"/></geometry></collision></link>
<joint name="fx" type="fixed"><parent link="l4"/><child link="l4b"/><origin xyz="0.01 0 -0.02" rpy="0 0.1 0"/></joint>
<link name="l4b"><inertial><origin xyz="0 0 0"/><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
<joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0 0 -0.12" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="5" velocity="2"/></joint>
<link name="l5"><inertial><origin xyz="0 0 -0.06"/><mass value="0.16"/><inertia ixx="0.000192" ixy="0" ixz="0" iyy="0.000192" iyz="0" izz="6.4e-05"/></inertial><collision><origin xyz="0 0 -0.06"/><geometry><cylinder radius="0.015" length="0.0960"/></geometry></collision></link>
<joint name="j6" type="continuous"><parent link="l5"/><child link="l6"/><origin xyz="0 0 -0.12" rpy="0.3 0 0.2"/><axis xyz="0 0 1"/></joint>
<link name="l6"><inertial><origin xyz="0 0 -0.06"/><mass value="0.18"/><inertia ixx="0.000216" ixy="0" ixz="0" iyy="0.000216" iyz="0" izz="7.2e-05"/></inertial><collision><origin xyz="0 0 -0.06"/><geometry><cylinder radius="0.015" length="0.0960"/></geometry></collision></link>
<joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/><origin xyz="0 0 -0.12" rpy="0 0 0"/><axis xyz="0.70710678 0.70710678 0"/><limit lower="-2.5" upper="2.5" effort="5" velocity="2"/></joint>
<link name="l7"><inertial><origin xyz="0 0 -0.06"/><mass value="0.2"/><inertia ixx="0.00024" ixy="0" ixz="0" iyy="0.00024" iyz="0" izz="8e-05"/></inertial><collision><origin xyz="0 0 -0.06"/><geometry><cylinder radius="0.015" length="0.0960"/></geometry></collision></link>
<joint name="tool" type="fixed"><parent link="l7"/><child link="tool0"/><origin xyz="0 0 -0.12"/></joint><link name="tool0"/>
</robot>
