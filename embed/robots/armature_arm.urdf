<?xml version="1.0"?>
<!--
  Two-link arm with rotor inertia (armature_arm.toml: floating root, armature):
    shoulder  revolute about the unit axis (0, 0.6, 0.8) of the base frame,
              0.5 m above the base origin;
    slide     prismatic along upper_arm's x axis, 0.2 m out from the shoulder;
    tool_mount fixed: end_effector 0.3 m along forearm's x (merged into forearm).
  At q = 0 the arm points along world x, i.e. it is horizontal.
  Inertias are about the COM in the rotated <inertial> frame, with products of
  inertia, and positive definite.
-->
<robot name="armature_arm">
  <link name="base"/>

  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-3.14" upper="3.14" effort="50" velocity="5"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.25 0.02 -0.01" rpy="0.1 -0.2 0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="-0.0003" iyy="0.045" iyz="0.0002" izz="0.046"/>
    </inertial>
  </link>

  <joint name="slide" type="prismatic">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.3" effort="100" velocity="1"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.15 -0.01 0.02" rpy="0 0.15 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="-0.0002" ixz="0.0001" iyy="0.02" iyz="0.0003" izz="0.021"/>
    </inertial>
  </link>

  <joint name="tool_mount" type="fixed">
    <parent link="forearm"/>
    <child link="end_effector"/>
    <origin xyz="0.3 0 0" rpy="0.2 0 0.5"/>
  </joint>
  <link name="end_effector">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0.00005" ixz="0" iyy="0.0005" iyz="0" izz="0.0006"/>
    </inertial>
  </link>
</robot>
