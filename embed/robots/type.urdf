<?xml version="1.0"?>
<!--
  A one-link pendulum whose file stem is a Rust keyword: the generator names
  its module `type_` (include_robot!(type_)). It has no sidecar on purpose:
  the build script must then watch only paths that exist (see
  tests/build_script.rs).
-->
<robot name="type">
  <link name="base"/>
  <joint name="hinge" type="continuous">
    <parent link="base"/>
    <child link="rod"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="rod">
    <inertial>
      <origin xyz="0 0 -0.5"/>
      <mass value="1"/>
      <inertia ixx="0.083" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>
