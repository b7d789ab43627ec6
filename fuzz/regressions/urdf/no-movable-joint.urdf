<?xml version="1.0"?>
<!-- Found by a random-seed run of tests/it/fuzz.rs: drake_models' skydio_2 quadrotor, one
     rigid body and no joint, once a mutation made urdf-rs accept it, loaded as an arm of no
     joint and the default gains panicked on its empty mass matrix. Written anew in its shape. -->
<robot name="body">
  <link name="base_link">
    <inertial>
      <mass value="0.8"/>
      <inertia ixx="0.0015" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <geometry>
        <box size="0.36 0.4 0.06"/>
      </geometry>
    </collision>
  </link>
</robot>
