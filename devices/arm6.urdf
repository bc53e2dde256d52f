<?xml version="1.0"?>
<!-- A 6-DoF serial haptic arm: the 3-DoF arm of arm3.urdf (base yaw, shoulder and elbow
     pitch, two 140 mm links) and a gimbal wrist (roll, pitch, yaw: three orthogonal axes at the reference pose, away from gimbal lock) carrying a 30 mm stylus,
     the layout of a desktop 6-DoF force-feedback arm. Illustrative masses and inertias; the
     hardware is in arm6.toml. -->
<robot name="arm6">
  <link name="base"/>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="0.15"/>
      <inertia ixx="1.5e-4" iyy="1.5e-4" izz="6.0e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.07 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="4.0e-6" iyy="1.4e-4" izz="1.4e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.07 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="3.0e-6" iyy="1.0e-4" izz="1.0e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="wrist_roll">
    <inertial>
      <origin xyz="0.01 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="2.0e-6" iyy="2.0e-6" izz="2.0e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="wrist_pitch">
    <inertial>
      <origin xyz="0.01 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="1.5e-6" iyy="1.5e-6" izz="1.5e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="pen">
    <inertial>
      <origin xyz="0.015 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.0e-7" iyy="1.0e-6" izz="1.0e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="stylus"/>
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="turret"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="2" velocity="20"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.10"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="2" velocity="20"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.14 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="0.0" effort="2" velocity="20"/>
  </joint>
  <joint name="roll1" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_roll"/>
    <origin xyz="0.14 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="0.5" velocity="20"/>
  </joint>
  <joint name="pitch" type="revolute">
    <parent link="wrist_roll"/>
    <child link="wrist_pitch"/>
    <origin xyz="0.02 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0.5" velocity="20"/>
  </joint>
  <joint name="yaw2" type="revolute">
    <parent link="wrist_pitch"/>
    <child link="pen"/>
    <origin xyz="0.02 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="0.5" velocity="20"/>
  </joint>
  <joint name="tip" type="fixed">
    <parent link="pen"/>
    <child link="stylus"/>
    <origin xyz="0.03 0 0"/>
  </joint>
</robot>
