<?xml version="1.0"?>
<!-- The paper's planar revolute-revolute arm (Koditschek, §3.3): link lengths l1 = 1 m and
     l2 = 0.6 m, all the mass of each link (1 kg) concentrated at its far end, joints about the
     base z axis (gravity acts along -z and does no work). Continuous joints: the torus. -->
<robot name="rr">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="1 0 0"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <collision><origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="1"/></geometry></collision>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.6 0 0"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <collision><origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="0.6"/></geometry></collision>
  </link>
  <link name="gripper"/>
  <joint name="shoulder" type="continuous">
    <parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="link1"/><child link="link2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="gripper_fixed" type="fixed">
    <parent link="link2"/><child link="gripper"/><origin xyz="0.6 0 0"/>
  </joint>
</robot>
