<?xml version="1.0"?>
<!-- A UR3-shaped arm written for natmo (Apache-2.0): the leaf layout of the ROS
     ur_description UR3 (base, ee_link, tool0) with the published UR3 link lengths and masses;
     primitive collision. Not a copy of any upstream file. -->
<robot name="ur3_like">
  <link name="base_link"><inertial><mass value="2.0"/><origin xyz="0 0 0"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial><collision><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision></link>
  <link name="base"></link>
  <joint name="base_link-base_fixed_joint" type="fixed"><parent link="base_link"/><child link="base"/><origin xyz="0 0 0" rpy="0 0 3.14159265"/></joint>
  <link name="shoulder_link"><inertial><mass value="2.0"/><origin xyz="0 0 0"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial><collision><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision></link>
  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link"/><child link="shoulder_link"/><origin xyz="0 0 0.1519" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="upper_arm_link"><inertial><mass value="3.42"/><origin xyz="0 0 0"/><inertia ixx="0.00342" ixy="0" ixz="0" iyy="0.00342" iyz="0" izz="0.00342"/></inertial><collision><geometry><cylinder radius="0.05" length="0.24"/></geometry></collision></link>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/><child link="upper_arm_link"/><origin xyz="0 0.1198 0" rpy="0 1.5707963 0"/><axis xyz="0 1 0"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="forearm_link"><inertial><mass value="1.26"/><origin xyz="0 0 0"/><inertia ixx="0.00126" ixy="0" ixz="0" iyy="0.00126" iyz="0" izz="0.00126"/></inertial><collision><geometry><cylinder radius="0.04" length="0.21"/></geometry></collision></link>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/><child link="forearm_link"/><origin xyz="0 -0.0925 0.24365" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="wrist_1_link"><inertial><mass value="0.8"/><origin xyz="0 0 0"/><inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0008"/></inertial><collision><geometry><cylinder radius="0.04" length="0.08"/></geometry></collision></link>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/><child link="wrist_1_link"/><origin xyz="0 0 0.21325" rpy="0 1.5707963 0"/><axis xyz="0 1 0"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="wrist_2_link"><inertial><mass value="0.8"/><origin xyz="0 0 0"/><inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0008"/></inertial><collision><geometry><cylinder radius="0.04" length="0.08"/></geometry></collision></link>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/><child link="wrist_2_link"/><origin xyz="0 0.08505 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="wrist_3_link"><inertial><mass value="0.35"/><origin xyz="0 0 0"/><inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.00035"/></inertial><collision><geometry><cylinder radius="0.035" length="0.04"/></geometry></collision></link>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/><child link="wrist_3_link"/><origin xyz="0 0 0.08535" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="ee_link"></link>
  <joint name="ee_fixed_joint" type="fixed"><parent link="wrist_3_link"/><child link="ee_link"/><origin xyz="0 0.0819 0" rpy="0 0 1.5707963"/></joint>
  <link name="tool0"></link>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed"><parent link="wrist_3_link"/><child link="tool0"/><origin xyz="0 0.0819 0" rpy="-1.5707963 0 0"/></joint>
</robot>
