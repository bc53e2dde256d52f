<?xml version="1.0"?>
<!-- A 3-DoF serial haptic arm (base yaw, shoulder pitch, elbow pitch), the layout of a
     desktop capstan-driven arm: two 140 mm links above a yawing base. Illustrative masses and
     inertias (aluminium tubes); the hardware is in arm3.toml. -->
<robot name="arm3">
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
  <joint name="tip" type="fixed">
    <parent link="forearm"/>
    <child link="stylus"/>
    <origin xyz="0.14 0 0"/>
  </joint>
</robot>
