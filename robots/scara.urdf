<?xml version="1.0"?>
<!-- A SCARA: two revolute joints about vertical axes (arms of 0.35 and 0.3 m at 0.4 m height)
     and a prismatic quill along -z with 0.25 m of travel. Gravity loads the quill only. -->
<robot name="scara" version="1.2">
  <link name="base">
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.08" length="0.4"/></geometry></collision>
  </link>
  <link name="arm1">
    <inertial><origin xyz="0.175 0 0"/><mass value="3"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.033" iyz="0" izz="0.033"/></inertial>
    <collision><origin xyz="0.175 0 0"/><geometry><box size="0.43 0.1 0.06"/></geometry></collision>
  </link>
  <link name="arm2">
    <inertial><origin xyz="0.15 0 0"/><mass value="2"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.016" iyz="0" izz="0.016"/></inertial>
    <collision><origin xyz="0.15 0 0"/><geometry><box size="0.38 0.08 0.05"/></geometry></collision>
  </link>
  <link name="quill">
    <inertial><origin xyz="0 0 0.15"/><mass value="0.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0001"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.015" length="0.3"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm1"/><origin xyz="0 0 0.43"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="arm1"/><child link="arm2"/><origin xyz="0.35 0 0.055"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="50" velocity="3"/></joint>
  <joint name="quill" type="prismatic"><parent link="arm2"/><child link="quill"/><origin xyz="0.3 0 0"/><axis xyz="0 0 -1"/><limit lower="0" upper="0.25" effort="100" velocity="0.5"/></joint>
  <joint name="tool_fixed" type="fixed"><parent link="quill"/><child link="tool"/></joint>
</robot>
