<?xml version="1.0"?>
<!-- The paper's planar revolute-revolute arm (Koditschek, §3.3): link lengths l1 = 1 m and
     l2 = 0.6 m, all the mass of each link (1 kg) concentrated at its far end, joints about the
     base z axis (gravity acts along -z and does no work). Here (written for natmo's tests) with joint limits: shoulder in [-0.5, 0.5], elbow in
     [0.2, 2.0] rad, a box in joint space. -->
<robot name="rr_limited">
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
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="link1"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="10" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="0.2" upper="2.0" effort="10" velocity="2"/>
  </joint>
  <joint name="gripper_fixed" type="fixed">
    <parent link="link2"/><child link="gripper"/><origin xyz="0.6 0 0"/>
  </joint>
</robot>
