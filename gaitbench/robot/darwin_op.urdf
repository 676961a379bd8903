<?xml version="1.0"?>
<!--
  Darwin-OP-class humanoid for gaitbench's Drake simulator: 20 servo joints, of which the 12 leg
  joints are revolute and driven (Drake's built-in PD actuators, gains set by the simulator) and
  the 6 arm joints and 2 head joints are fixed, carrying their links' mass.

  Sources (see /work/shared/robots/darwin-op.md):
  [A]  HumaRobotics/darwin_description, urdf/darwin.urdf (BSD-2): leg joint positions, link masses,
       neck/head and shoulder offsets (j_pan z 0.0235, j_tilt +0.02715, shoulders y +-0.06035 and
       a further 0.02165 outward, upper arm 0.060 m).
  [A'] bit-bots/robotis_op_common, darwin_leg.urdf.xacro.xml (BSD): joint limits.
  [D]  ROBOTIS Darwin-OP framework Kinematics.cpp: thigh 93.0 mm, calf 93.0 mm, ankle-to-sole
       33.5 mm, hip-to-sole 219.5 mm, hip lateral offset 37.0 mm.
  [F]  ROBOTIS e-manual, Dynamixel MX-28: stall torque 2.5 N m at 12 V, no-load 55 rpm = 5.76 rad/s.
  Total height 0.455 m with straight legs (published Darwin-OP height 454.5 mm).

  Conventions: x forward, y left, z up. Every link frame is parallel to the torso frame at q = 0
  (legs straight), and every joint axis is the +x, +y or +z axis of that frame, the same direction
  on both legs: hip yaw +z, hip roll +x, hip pitch +y (leg flexion forward is negative), knee +y
  (flexion positive), ankle pitch +y, ankle roll +x.

  Masses are A's published values (3.109 kg in total); the simulator scales every mass and
  inertia by its mass_scale (default 2.9 / 3.11) at load time. A's inertia tensors are unusable
  (about 1000x too large, some copy-pasted), so each link's inertia is that of a solid box of its
  mass and approximate size (servo MX-28: 35.6 x 50.6 x 35.5 mm), about the link's centre of mass.
  Only the feet collide: four corner spheres per foot on the sole plate (0.104 x 0.066 m,
  centred 0.010 m outward of the ankle), which gives four contact points per foot under point
  contact. Their friction is replaced by the simulator's configured value.
-->
<robot name="darwin_op" xmlns:drake="http://drake.mit.edu">

  <!-- Torso, A's MP_BODY (0.9756 kg). Frame origin at shoulder height; box 0.102 x 0.109 x 0.106 m (A's placeholder box) from just above the shoulders down to the hip-yaw servos; A's CoM x. -->
  <link name="torso">
    <inertial>
      <origin xyz="-0.003 0 -0.039"/>
      <mass value="0.975599"/>
      <inertia ixx="1.8794e-03" ixy="0" ixz="0" iyy="1.7593e-03" iyz="0" izz="1.8118e-03"/>
    </inertial>
    <visual>
      <origin xyz="-0.003 0 -0.039"/>
      <geometry><box size="0.102 0.109 0.106"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>

  <!-- Head: pan and tilt fixed at 0 (A's j_pan, j_tilt). -->
  <!-- Neck, A's MP_NECK (0.0244 kg): between the pan axis and the tilt axis. -->
  <link name="neck">
    <inertial>
      <origin xyz="0 0 0.0136"/>
      <mass value="0.0243577"/>
      <inertia ixx="2.4842e-06" ixy="0" ixz="0" iyy="5.6121e-06" iyz="0" izz="5.0928e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0136"/>
      <geometry><box size="0.045 0.022 0.0272"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="head_pan" type="fixed">
    <parent link="torso"/>
    <child link="neck"/>
    <origin xyz="0 0 0.0235"/>
  </joint>
  <!-- Head, A's MP_HEAD (0.158 kg); its top is 0.11325 m above the torso origin, so the robot is 0.455 m tall with straight legs. -->
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.0313"/>
      <mass value="0.158042"/>
      <inertia ixx="1.0455e-04" ixy="0" ixz="0" iyy="1.0062e-04" iyz="0" izz="1.0194e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0313"/>
      <geometry><box size="0.061 0.0634 0.0626"/></geometry>
      <material><color rgba="0.35 0.35 0.4 1"/></material>
    </visual>
  </link>
  <joint name="head_tilt" type="fixed">
    <parent link="neck"/>
    <child link="head"/>
    <origin xyz="0 0 0.02715"/>
  </joint>

  <!-- Left arm: hanging down, fixed (A's shoulder, high arm and low arm links). -->
  <!-- Left shoulder bracket, A's MP_SHOULDER (0.0259 kg). -->
  <link name="l_shoulder">
    <inertial>
      <origin xyz="0 0.0108 0"/>
      <mass value="0.025913"/>
      <inertia ixx="3.3638e-06" ixy="0" ixz="0" iyy="2.9044e-06" iyz="0" izz="1.5650e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0108 0"/>
      <geometry><box size="0.016 0.02165 0.033"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_shoulder_pitch" type="fixed">
    <parent link="torso"/>
    <child link="l_shoulder"/>
    <origin xyz="0 0.06035 0"/>
  </joint>
  <!-- Left upper arm, A's MP_ARM_HIGH (0.1684 kg), 0.060 m; CoM 0.036 m from the shoulder as in A. -->
  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.036"/>
      <mass value="0.168377"/>
      <inertia ixx="6.4881e-05" ixy="0" ixz="0" iyy="6.7702e-05" iyz="0" izz="3.1557e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.036"/>
      <geometry><box size="0.035 0.032 0.06"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_shoulder_roll" type="fixed">
    <parent link="l_shoulder"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0.02165 -0.016"/>
  </joint>
  <!-- Left lower arm with gripper, A's MP_ARM_LOW (0.0593 kg), 0.112 m (A's wrist 0.048 + gripper 0.064). -->
  <link name="l_lower_arm">
    <inertial>
      <origin xyz="0 0 -0.056"/>
      <mass value="0.0592885"/>
      <inertia ixx="6.7036e-05" ixy="0" ixz="0" iyy="6.7036e-05" iyz="0" izz="1.0119e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.056"/>
      <geometry><box size="0.032 0.032 0.112"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_elbow" type="fixed">
    <parent link="l_upper_arm"/>
    <child link="l_lower_arm"/>
    <origin xyz="0 0 -0.06"/>
  </joint>

  <!-- Right arm: hanging down, fixed (A's shoulder, high arm and low arm links). -->
  <!-- Right shoulder bracket, A's MP_SHOULDER (0.0259 kg). -->
  <link name="r_shoulder">
    <inertial>
      <origin xyz="0 -0.0108 0"/>
      <mass value="0.025913"/>
      <inertia ixx="3.3638e-06" ixy="0" ixz="0" iyy="2.9044e-06" iyz="0" izz="1.5650e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0108 0"/>
      <geometry><box size="0.016 0.02165 0.033"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_shoulder_pitch" type="fixed">
    <parent link="torso"/>
    <child link="r_shoulder"/>
    <origin xyz="0 -0.06035 0"/>
  </joint>
  <!-- Right upper arm, A's MP_ARM_HIGH (0.1684 kg), 0.060 m; CoM 0.036 m from the shoulder as in A. -->
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.036"/>
      <mass value="0.168377"/>
      <inertia ixx="6.4881e-05" ixy="0" ixz="0" iyy="6.7702e-05" iyz="0" izz="3.1557e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.036"/>
      <geometry><box size="0.035 0.032 0.06"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_shoulder_roll" type="fixed">
    <parent link="r_shoulder"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 -0.02165 -0.016"/>
  </joint>
  <!-- Right lower arm with gripper, A's MP_ARM_LOW (0.0593 kg), 0.112 m (A's wrist 0.048 + gripper 0.064). -->
  <link name="r_lower_arm">
    <inertial>
      <origin xyz="0 0 -0.056"/>
      <mass value="0.0592885"/>
      <inertia ixx="6.7036e-05" ixy="0" ixz="0" iyy="6.7036e-05" iyz="0" izz="1.0119e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.056"/>
      <geometry><box size="0.032 0.032 0.112"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_elbow" type="fixed">
    <parent link="r_upper_arm"/>
    <child link="r_lower_arm"/>
    <origin xyz="0 0 -0.06"/>
  </joint>

  <!-- Left leg (kinematics A and D, limits A'). -->
  <!-- Left hip-yaw link, A's MP_PELVIS (0.167 kg both sides; A's 0.197 on the right is a typo); CoM 0.0184 m below the yaw axis as in A. -->
  <link name="l_pelvis">
    <inertial>
      <origin xyz="0 0 -0.0184"/>
      <mass value="0.167"/>
      <inertia ixx="4.6823e-05" ixy="0" ixz="0" iyy="4.0909e-05" iyz="0" izz="5.0448e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0184"/>
      <geometry><box size="0.04 0.045 0.0366"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="l_pelvis"/>
    <origin xyz="-0.005 0.037 -0.09355"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="0.69" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Left hip-roll link, A's MP_THIGH1 (0.1190 kg): the hip-pitch servo at the hip centre. -->
  <link name="l_hip">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.119043"/>
      <inertia ixx="3.7972e-05" ixy="0" ixz="0" iyy="2.5075e-05" iyz="0" izz="3.7902e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.0355 0.0506 0.0356"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_hip_roll" type="revolute">
    <parent link="l_pelvis"/>
    <child link="l_hip"/>
    <origin xyz="0 0 -0.028652"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.93" upper="1.0" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Left thigh, A's MP_THIGH2 (0.1190 kg), 93.0 mm; CoM 0.063 m below the hip as in A. -->
  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 -0.063"/>
      <mass value="0.119043"/>
      <inertia ixx="1.0589e-04" ixy="0" ixz="0" iyy="9.8373e-05" iyz="0" izz="3.2661e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.063"/>
      <geometry><box size="0.0356 0.045 0.093"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.68" upper="0.5" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Left shank, A's MP_TIBIA (0.0703 kg), 93.0 mm. -->
  <link name="l_shank">
    <inertial>
      <origin xyz="0 0 -0.0465"/>
      <mass value="0.0703098"/>
      <inertia ixx="6.2541e-05" ixy="0" ixz="0" iyy="5.5949e-05" iyz="0" izz="1.7138e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0465"/>
      <geometry><box size="0.03 0.045 0.093"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.093"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.25" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Left ankle-pitch link, A's MP_ANKLE1 (0.1671 kg): the ankle-roll servo at the ankle centre. -->
  <link name="l_ankle">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.167108"/>
      <inertia ixx="5.3304e-05" ixy="0" ixz="0" iyy="3.5199e-05" iyz="0" izz="5.3205e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.0355 0.0506 0.0356"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_shank"/>
    <child link="l_ankle"/>
    <origin xyz="0 0 -0.093"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.39" upper="1.22" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Left foot, A's MP_ANKLE2 (0.0795 kg): sole plate 0.104 x 0.066 x 0.008 m, its underside 0.0335 m below the ankle axes (D), centred 0.010 m outward. -->
  <link name="l_foot">
    <inertial>
      <origin xyz="0 0.01 -0.0295"/>
      <mass value="0.0794462"/>
      <inertia ixx="2.9263e-05" ixy="0" ixz="0" iyy="7.2031e-05" iyz="0" izz="1.0045e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0.01 -0.0295"/>
      <geometry><box size="0.104 0.066 0.008"/></geometry>
      <material><color rgba="0.6 0.2 0.2 1"/></material>
    </visual>
    <collision name="l_foot_toe_outer">
      <origin xyz="0.047 0.038 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="l_foot_toe_inner">
      <origin xyz="0.047 -0.018 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="l_foot_heel_outer">
      <origin xyz="-0.047 0.038 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="l_foot_heel_inner">
      <origin xyz="-0.047 -0.018 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_ankle"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.02" upper="0.6" effort="2.5" velocity="5.76"/>
  </joint>

  <!-- Right leg (kinematics A and D, limits A'). -->
  <!-- Right hip-yaw link, A's MP_PELVIS (0.167 kg both sides; A's 0.197 on the right is a typo); CoM 0.0184 m below the yaw axis as in A. -->
  <link name="r_pelvis">
    <inertial>
      <origin xyz="0 0 -0.0184"/>
      <mass value="0.167"/>
      <inertia ixx="4.6823e-05" ixy="0" ixz="0" iyy="4.0909e-05" iyz="0" izz="5.0448e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0184"/>
      <geometry><box size="0.04 0.045 0.0366"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="r_pelvis"/>
    <origin xyz="-0.005 -0.037 -0.09355"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.66" upper="2.42" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Right hip-roll link, A's MP_THIGH1 (0.1190 kg): the hip-pitch servo at the hip centre. -->
  <link name="r_hip">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.119043"/>
      <inertia ixx="3.7972e-05" ixy="0" ixz="0" iyy="2.5075e-05" iyz="0" izz="3.7902e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.0355 0.0506 0.0356"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_hip_roll" type="revolute">
    <parent link="r_pelvis"/>
    <child link="r_hip"/>
    <origin xyz="0 0 -0.028652"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.01" upper="1.01" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Right thigh, A's MP_THIGH2 (0.1190 kg), 93.0 mm; CoM 0.063 m below the hip as in A. -->
  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.063"/>
      <mass value="0.119043"/>
      <inertia ixx="1.0589e-04" ixy="0" ixz="0" iyy="9.8373e-05" iyz="0" izz="3.2661e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.063"/>
      <geometry><box size="0.0356 0.045 0.093"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.77" upper="0.45" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Right shank, A's MP_TIBIA (0.0703 kg), 93.0 mm. -->
  <link name="r_shank">
    <inertial>
      <origin xyz="0 0 -0.0465"/>
      <mass value="0.0703098"/>
      <inertia ixx="6.2541e-05" ixy="0" ixz="0" iyy="5.5949e-05" iyz="0" izz="1.7138e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0465"/>
      <geometry><box size="0.03 0.045 0.093"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.093"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.25" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Right ankle-pitch link, A's MP_ANKLE1 (0.1671 kg): the ankle-roll servo at the ankle centre. -->
  <link name="r_ankle">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.167108"/>
      <inertia ixx="5.3304e-05" ixy="0" ixz="0" iyy="3.5199e-05" iyz="0" izz="5.3205e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><box size="0.0355 0.0506 0.0356"/></geometry>
      <material><color rgba="0.25 0.25 0.25 1"/></material>
    </visual>
  </link>
  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_shank"/>
    <child link="r_ankle"/>
    <origin xyz="0 0 -0.093"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.38" upper="1.24" effort="2.5" velocity="5.76"/>
  </joint>
  <!-- Right foot, A's MP_ANKLE2 (0.0795 kg): sole plate 0.104 x 0.066 x 0.008 m, its underside 0.0335 m below the ankle axes (D), centred 0.010 m outward. -->
  <link name="r_foot">
    <inertial>
      <origin xyz="0 -0.01 -0.0295"/>
      <mass value="0.0794462"/>
      <inertia ixx="2.9263e-05" ixy="0" ixz="0" iyy="7.2031e-05" iyz="0" izz="1.0045e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.01 -0.0295"/>
      <geometry><box size="0.104 0.066 0.008"/></geometry>
      <material><color rgba="0.6 0.2 0.2 1"/></material>
    </visual>
    <collision name="r_foot_toe_outer">
      <origin xyz="0.047 -0.038 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="r_foot_toe_inner">
      <origin xyz="0.047 0.018 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="r_foot_heel_outer">
      <origin xyz="-0.047 -0.038 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="r_foot_heel_inner">
      <origin xyz="-0.047 0.018 -0.0285"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_ankle"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.68" upper="1.04" effort="2.5" velocity="5.76"/>
  </joint>

  <!-- One actuator per leg joint, named after its joint: effort 2.5 N m (F, the joint's
       limit); the simulator sets the PD gains and may override the effort limit. -->
  <transmission name="l_hip_yaw_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_hip_yaw"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="l_hip_yaw"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="l_hip_roll_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_hip_roll"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="l_hip_roll"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="l_hip_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_hip_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="l_hip_pitch"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="l_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_knee"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="l_knee"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="l_ankle_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_ankle_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="l_ankle_pitch"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="l_ankle_roll_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_ankle_roll"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="l_ankle_roll"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="r_hip_yaw_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="r_hip_yaw"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="r_hip_yaw"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="r_hip_roll_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="r_hip_roll"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="r_hip_roll"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="r_hip_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="r_hip_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="r_hip_pitch"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="r_knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="r_knee"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="r_knee"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="r_ankle_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="r_ankle_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="r_ankle_pitch"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="r_ankle_roll_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="r_ankle_roll"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="r_ankle_roll"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
