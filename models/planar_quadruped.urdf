<?xml version="1.0" ?>
<!--
  Planar quadruped: the MIT Mini Cheetah planarized as in the seed paper's code
  (Nganga, Second-order-Hybrid-Systems-DDP-), each leg standing for a left/right pair
  ("legs doubled"). Motion is in the x-z plane; every joint is revolute about +y.
  rbdgen adds the planar root chain (root_x, root_z, root_ry) from planar_quadruped.toml.

  From the paper's setup (see DESIGN.md, "Planar quadruped"):
    body   5.46 kg  (3.3 body + 4 x 0.54 ab/ad), CoM at origin, Iyy 0.1164
    thigh  1.268 kg (2 x 0.634), CoM (0, 0.016, -0.02), Iyy 0.004206 (2 x 0.002103)
    shank  0.128 kg (2 x 0.064), CoM (0, 0, -0.061),    Iyy 0.000496 (2 x 0.000248)
    hips at body x = +0.19 (front) / -0.19 (back); knee 0.209 below the hip along
    the thigh's -z; foot point (0, 0, -0.195) in the shank (knee) frame; total 8.252 kg.
  Ixx and Izz are not used by planar motion; they are chosen here from the 3D Mini Cheetah
  (pybullet_data/mini_cheetah/mini_cheetah.urdf) so each inertia is physically realizable:
    body:  Ixx = 0.011253 + 4 x 0.000381 + 0.54 x sum(y^2) of the ab/ad CoMs      ~ 0.0208
           Izz = 0.042673 + 4 x 0.000444 + 0.54 x sum(x^2 + y^2) of the ab/ad CoMs ~ 0.1304
           (the same construction gives Iyy = 0.116419, the paper's 0.1164)
    thigh: Ixx = 2 x 0.001983, Izz = 2 x 0.000408
    shank: Ixx = 2 x 0.000245, Izz = 2 x 0.000006
  Products of inertia are zero. Effort limit 34 Nm on the four leg joints (the paper's |u|).
-->
<robot name="planar_quadruped">
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5.46"/>
      <inertia ixx="0.0208" ixy="0" ixz="0" iyy="0.1164" iyz="0" izz="0.1304"/>
    </inertial>
  </link>

  <!-- front leg -->
  <joint name="front_hip" type="revolute">
    <parent link="body"/>
    <child link="front_thigh"/>
    <origin xyz="0.19 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="34" velocity="40"/>
  </joint>
  <link name="front_thigh">
    <inertial>
      <origin xyz="0 0.016 -0.02" rpy="0 0 0"/>
      <mass value="1.268"/>
      <inertia ixx="0.003966" ixy="0" ixz="0" iyy="0.004206" iyz="0" izz="0.000816"/>
    </inertial>
  </link>
  <joint name="front_knee" type="revolute">
    <parent link="front_thigh"/>
    <child link="front_shank"/>
    <origin xyz="0 0 -0.209" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="0.2" effort="34" velocity="40"/>
  </joint>
  <link name="front_shank">
    <inertial>
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <mass value="0.128"/>
      <inertia ixx="0.00049" ixy="0" ixz="0" iyy="0.000496" iyz="0" izz="0.000012"/>
    </inertial>
  </link>

  <!-- back leg -->
  <joint name="back_hip" type="revolute">
    <parent link="body"/>
    <child link="back_thigh"/>
    <origin xyz="-0.19 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="34" velocity="40"/>
  </joint>
  <link name="back_thigh">
    <inertial>
      <origin xyz="0 0.016 -0.02" rpy="0 0 0"/>
      <mass value="1.268"/>
      <inertia ixx="0.003966" ixy="0" ixz="0" iyy="0.004206" iyz="0" izz="0.000816"/>
    </inertial>
  </link>
  <joint name="back_knee" type="revolute">
    <parent link="back_thigh"/>
    <child link="back_shank"/>
    <origin xyz="0 0 -0.209" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="0.2" effort="34" velocity="40"/>
  </joint>
  <link name="back_shank">
    <inertial>
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <mass value="0.128"/>
      <inertia ixx="0.00049" ixy="0" ixz="0" iyy="0.000496" iyz="0" izz="0.000012"/>
    </inertial>
  </link>
</robot>
