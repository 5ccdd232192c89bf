<?xml version="1.0"?>
<!--
  A wrist with coupled <mimic> joints (mimic_gripper.toml: floating root,
  mimic = "coupled"). Coordinates: the root chain, wrist, finger_left, tip.
    wrist        revolute, independent
    finger_left  prismatic, independent (the leader)
    finger_right prismatic, mimics finger_left: q = -1.0 q_left + 0.01
    thumb        revolute, mimics wrist:       q = 0.5 q_wrist + 0.2
    tip          revolute below the thumb, independent
-->
<robot name="mimic_gripper">
  <link name="palm">
    <inertial><origin xyz="0 0 0.02"/><mass value="1.5"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0" iyy="0.005" iyz="0.0001" izz="0.003"/></inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="palm"/><child link="hand"/>
    <origin xyz="0 0 0.05" rpy="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="20" velocity="5"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.01 0 0.03" rpy="0 0.2 0"/><mass value="0.8"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.0025" iyz="0" izz="0.0015"/></inertial>
  </link>
  <joint name="finger_left" type="prismatic">
    <parent link="hand"/><child link="left"/>
    <origin xyz="0 0.02 0.06"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="50" velocity="0.5"/>
  </joint>
  <link name="left">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00005"/></inertial>
  </link>
  <joint name="finger_right" type="prismatic">
    <parent link="hand"/><child link="right"/>
    <origin xyz="0 -0.02 0.06"/><axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="50" velocity="0.5"/>
    <mimic joint="finger_left" multiplier="-1.0" offset="0.01"/>
  </joint>
  <link name="right">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.12"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00012" iyz="0" izz="0.00005"/></inertial>
  </link>
  <joint name="thumb" type="revolute">
    <parent link="hand"/><child link="thumb_link"/>
    <origin xyz="0.03 0 0.04" rpy="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="5"/>
    <mimic joint="wrist" multiplier="0.5" offset="0.2"/>
  </joint>
  <link name="thumb_link">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.15"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="tip" type="revolute">
    <parent link="thumb_link"/><child link="tip_link"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="5" velocity="5"/>
  </joint>
  <link name="tip_link">
    <inertial><origin xyz="0.01 0 0"/><mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00002"/></inertial>
  </link>
</robot>
