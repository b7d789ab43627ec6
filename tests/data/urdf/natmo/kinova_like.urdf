<?xml version="1.0"?>
<!-- A Kinova-Jaco-shaped 6-joint arm with a three-finger hand, written for natmo
     (Apache-2.0): the link layout of Kinova's j2n6s300 (end_effector frame, three fingers
     with a revolute finger joint and a revolute tip joint each) with round link lengths.
     Not a copy of any upstream file. -->
<robot name="kinova_like">
  <link name="root"></link>
  <link name="j2n6s300_link_base"><inertial><mass value="0.46"/><origin xyz="0 0 0"/><inertia ixx="0.00046" ixy="0" ixz="0" iyy="0.00046" iyz="0" izz="0.00046"/></inertial><collision><geometry><cylinder radius="0.04" length="0.15"/></geometry></collision></link>
  <joint name="j2n6s300_joint_base" type="fixed"><parent link="root"/><child link="j2n6s300_link_base"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="j2n6s300_link_1"><inertial><mass value="0.75"/><origin xyz="0 0 0"/><inertia ixx="0.00075" ixy="0" ixz="0" iyy="0.00075" iyz="0" izz="0.00075"/></inertial><collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision></link>
  <joint name="j2n6s300_joint_1" type="continuous"><parent link="j2n6s300_link_base"/><child link="j2n6s300_link_1"/><origin xyz="0 0 0.15675" rpy="3.14159265 0 3.14159265"/><axis xyz="0 0 1"/></joint>
  <link name="j2n6s300_link_2"><inertial><mass value="0.99"/><origin xyz="0 0 0"/><inertia ixx="0.00099" ixy="0" ixz="0" iyy="0.00099" iyz="0" izz="0.00099"/></inertial><collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision></link>
  <joint name="j2n6s300_joint_2" type="revolute"><parent link="j2n6s300_link_1"/><child link="j2n6s300_link_2"/><origin xyz="0 0.0016 -0.11875" rpy="-1.5707963 0 3.14159265"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="j2n6s300_link_3"><inertial><mass value="0.67"/><origin xyz="0 0 0"/><inertia ixx="0.00067" ixy="0" ixz="0" iyy="0.00067" iyz="0" izz="0.00067"/></inertial><collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision></link>
  <joint name="j2n6s300_joint_3" type="revolute"><parent link="j2n6s300_link_2"/><child link="j2n6s300_link_3"/><origin xyz="0 -0.410 0" rpy="0 3.14159265 0"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="56" velocity="3.14"/></joint>
  <link name="j2n6s300_link_4"><inertial><mass value="0.43"/><origin xyz="0 0 0"/><inertia ixx="0.00043" ixy="0" ixz="0" iyy="0.00043" iyz="0" izz="0.00043"/></inertial><collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision></link>
  <joint name="j2n6s300_joint_4" type="continuous"><parent link="j2n6s300_link_3"/><child link="j2n6s300_link_4"/><origin xyz="0 0.2073 -0.0114" rpy="-1.5707963 0 3.14159265"/><axis xyz="0 0 1"/></joint>
  <link name="j2n6s300_link_5"><inertial><mass value="0.43"/><origin xyz="0 0 0"/><inertia ixx="0.00043" ixy="0" ixz="0" iyy="0.00043" iyz="0" izz="0.00043"/></inertial><collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision></link>
  <joint name="j2n6s300_joint_5" type="continuous"><parent link="j2n6s300_link_4"/><child link="j2n6s300_link_5"/><origin xyz="0 0 -0.10375" rpy="1.0471976 0 3.14159265"/><axis xyz="0 0 1"/></joint>
  <link name="j2n6s300_link_6"><inertial><mass value="0.36"/><origin xyz="0 0 0"/><inertia ixx="0.00036" ixy="0" ixz="0" iyy="0.00036" iyz="0" izz="0.00036"/></inertial><collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision></link>
  <joint name="j2n6s300_joint_6" type="continuous"><parent link="j2n6s300_link_5"/><child link="j2n6s300_link_6"/><origin xyz="0 0 -0.10375" rpy="1.0471976 0 3.14159265"/><axis xyz="0 0 1"/></joint>
  <link name="j2n6s300_end_effector"></link>
  <joint name="j2n6s300_joint_end_effector" type="fixed"><parent link="j2n6s300_link_6"/><child link="j2n6s300_end_effector"/><origin xyz="0 0 -0.16" rpy="3.14159265 0 1.5707963"/></joint>
  <link name="j2n6s300_link_finger_1"><inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial><collision><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision></link>
  <joint name="j2n6s300_joint_finger_1" type="revolute"><parent link="j2n6s300_link_6"/><child link="j2n6s300_link_finger_1"/><origin xyz="0.00279 0.03126 -0.11467" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="1.51" effort="2" velocity="1"/></joint>
  <link name="j2n6s300_link_finger_tip_1"><inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial><collision><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision></link>
  <joint name="j2n6s300_joint_finger_tip_1" type="revolute"><parent link="j2n6s300_link_finger_1"/><child link="j2n6s300_link_finger_tip_1"/><origin xyz="0.044 -0.003 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="2" effort="2" velocity="1"/></joint>
  <link name="j2n6s300_link_finger_2"><inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial><collision><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision></link>
  <joint name="j2n6s300_joint_finger_2" type="revolute"><parent link="j2n6s300_link_6"/><child link="j2n6s300_link_finger_2"/><origin xyz="0.02226 -0.02707 -0.11482" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="1.51" effort="2" velocity="1"/></joint>
  <link name="j2n6s300_link_finger_tip_2"><inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial><collision><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision></link>
  <joint name="j2n6s300_joint_finger_tip_2" type="revolute"><parent link="j2n6s300_link_finger_2"/><child link="j2n6s300_link_finger_tip_2"/><origin xyz="0.044 -0.003 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="2" effort="2" velocity="1"/></joint>
  <link name="j2n6s300_link_finger_3"><inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial><collision><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision></link>
  <joint name="j2n6s300_joint_finger_3" type="revolute"><parent link="j2n6s300_link_6"/><child link="j2n6s300_link_finger_3"/><origin xyz="-0.02226 -0.02707 -0.11482" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="1.51" effort="2" velocity="1"/></joint>
  <link name="j2n6s300_link_finger_tip_3"><inertial><mass value="0.01"/><origin xyz="0 0 0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial><collision><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision></link>
  <joint name="j2n6s300_joint_finger_tip_3" type="revolute"><parent link="j2n6s300_link_finger_3"/><child link="j2n6s300_link_finger_tip_3"/><origin xyz="0.044 -0.003 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="2" effort="2" velocity="1"/></joint>
</robot>
