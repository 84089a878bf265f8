<?xml version="1.0"?>
<!--
  MOCA-MAN arm side: Franka Emika Panda + human-robot admittance interface + Pisa/IIT SoftHand.
  The mobile base (Robotnik SUMMIT-XL STEEL) is NOT in this file: it is added in front of panda_link0
  by the robot configuration (moca.ron: joints base_x, base_y, base_yaw and the mount transform).

  Sources (see robots/moca/README.md for the full table):
  - Kinematics: official Franka modified Denavit-Hartenberg parameters (Craig convention),
    Franka Control Interface documentation, "Robot and interface specifications".
    Joint i origin = RotX(alpha_{i-1}) TransX(a_{i-1}) TransZ(d_i), i.e. xyz = (a, -sin(alpha) d, cos(alpha) d),
    rpy = (alpha, 0, 0). Flange 0.107 m along z7.
  - Limits: Franka datasheet (position, velocity, effort), as listed in docs/spec.md §Panda.
  - Inertials of links 1-7: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca,
    "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of Feasible Parameters
    Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019, supplementary material Tables VIII-IX
    (mass, centre of mass and inertia about the centre of mass, in the DH link frames; the frames of
    this file are those DH frames).
  - panda_link0 and everything beyond the flange are documented lumped estimates (README.md).
-->
<robot name="moca_arm">
  <!-- Estimate: arm mass about 18 kg (datasheet) minus 16.06 kg identified for links 1-7; a 0.20 x 0.20 x 0.12 m box. -->
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.04 0 0.06" rpy="0 0 0"/>
      <mass value="1.94"/>
      <inertia ixx="0.008794666666666666" ixy="0" ixz="0" iyy="0.008794666666666666" iyz="0" izz="0.012933333333333335"/>
    </inertial>
  </link>
  <link name="panda_link1">
    <!-- Gaz et al. 2019, link 1 -->
    <inertial>
      <origin xyz="0.003875 0.002081 0" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
  </link>
  <joint name="panda_joint1" type="revolute">
    <!-- DH: a=0, d=0.333, alpha=+0.00 pi -->
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <!-- Gaz et al. 2019, link 2 -->
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
  </link>
  <joint name="panda_joint2" type="revolute">
    <!-- DH: a=0, d=0, alpha=-0.50 pi -->
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <!-- Gaz et al. 2019, link 3 -->
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
  </link>
  <joint name="panda_joint3" type="revolute">
    <!-- DH: a=0, d=0.316, alpha=+0.50 pi -->
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <!-- Gaz et al. 2019, link 4 -->
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
  </link>
  <joint name="panda_joint4" type="revolute">
    <!-- DH: a=0.0825, d=0, alpha=+0.50 pi -->
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link5">
    <!-- Gaz et al. 2019, link 5 -->
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
  </link>
  <joint name="panda_joint5" type="revolute">
    <!-- DH: a=-0.0825, d=0.384, alpha=-0.50 pi -->
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <!-- Gaz et al. 2019, link 6 -->
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
  </link>
  <joint name="panda_joint6" type="revolute">
    <!-- DH: a=0, d=0, alpha=+0.50 pi -->
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <!-- Gaz et al. 2019, link 7 -->
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
  </link>
  <joint name="panda_joint7" type="revolute">
    <!-- DH: a=0.088, d=0, alpha=+0.50 pi -->
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <!-- The flange (massless frame), 0.107 m along z7. -->
  <link name="panda_link8"/>
  <joint name="panda_joint8" type="fixed">
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
  </joint>
  <!-- Admittance interface (Kim et al. 2020, sec. III-A): 271 x 140 x 102 mm, 0.47 kg with FT sensor
       and brace. Lumped estimate: a uniform box, 140 mm along x, 271 mm along y, 102 mm along z,
       centred 0.105 m towards -y (the side where the forearm brace sits) and 0.03 m above the flange. -->
  <link name="moca_interface">
    <inertial>
      <origin xyz="0 -0.105 0.03" rpy="0 0 0"/>
      <mass value="0.47"/>
      <inertia ixx="0.0032839291666666662" ixy="0" ixz="0" iyy="0.0011751566666666666" iyz="0" izz="0.0036441058333333332"/>
    </inertial>
  </link>
  <joint name="moca_interface_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="panda_link8"/>
    <child link="moca_interface"/>
  </joint>
  <!-- Pisa/IIT SoftHand (Catalano et al., IJRR 2014: about 0.5 kg). Lumped estimate: a uniform box
       90 x 50 x 150 mm whose base sits 0.06 m beyond the flange (the interface's mounting plate). -->
  <link name="softhand">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0010416666666666667" ixy="0" ixz="0" iyy="0.0012749999999999999" iyz="0" izz="0.00044166666666666665"/>
    </inertial>
  </link>
  <joint name="softhand_joint" type="fixed">
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <parent link="moca_interface"/>
    <child link="softhand"/>
  </joint>
  <!-- The controlled end-effector frame: the SoftHand palm centre, 0.12 m beyond the hand's base. -->
  <link name="moca_ee"/>
  <joint name="moca_ee_joint" type="fixed">
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <parent link="softhand"/>
    <child link="moca_ee"/>
  </joint>
  <!-- The ATI Mini-45 FT sensor frame: 210 mm from the EE frame along the EE's -y, axes parallel
       (docs/spec.md §Interface; the offset is configuration in the admittance interface too). -->
  <link name="moca_ft_sensor"/>
  <joint name="moca_ft_sensor_joint" type="fixed">
    <origin xyz="0 -0.21 0" rpy="0 0 0"/>
    <parent link="moca_ee"/>
    <child link="moca_ft_sensor"/>
  </joint>
</robot>
