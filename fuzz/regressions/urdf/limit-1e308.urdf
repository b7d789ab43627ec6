<?xml version="1.0"?>
<!-- Found by tests/it/fuzz.rs on CI: drake's Acrobot.urdf with a revolute limit of [1e308, 1.7e308]: its mid-range home is infinite (a sibling of the mass 1e308 that CI found)
     loaded, and its gravity torques were infinite. Written anew in its shape. -->
<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 -0.5"/>
      <mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0 0 -1"/>
      <mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="upper"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <limit lower="1e308" upper="1.7e308" effort="1" velocity="1"/>
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="0 0.1 -1"/>
    <axis xyz="1 0 0"/>
  </joint>
</robot>
