<?xml version="1.0"?>
<!-- A planar 3R arm in the horizontal xy plane: links of 0.5, 0.4 and 0.3 m, uniform rods of
     1.0, 0.8 and 0.5 kg, joint limits of +-2.6 rad. -->
<robot name="planar3" version="1.2">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0.25 0 0"/><mass value="1.0"/><inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0211" iyz="0" izz="0.0211"/></inertial>
    <collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.04" length="0.5"/></geometry></collision>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.2 0 0"/><mass value="0.8"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0109" iyz="0" izz="0.0109"/></inertial>
    <collision><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.04" length="0.4"/></geometry></collision>
  </link>
  <link name="link3">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.5"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0038" iyz="0" izz="0.0038"/></inertial>
    <collision><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.04" length="0.3"/></geometry></collision>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/><limit lower="-2.6" upper="2.6" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-2.6" upper="2.6" effort="50" velocity="3"/></joint>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit lower="-2.6" upper="2.6" effort="50" velocity="3"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="link3"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
</robot>
