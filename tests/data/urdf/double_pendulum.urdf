<?xml version="1.0"?>
<!-- A double pendulum hanging from a pivot 1 m up: two links swinging about
     the y axis. upper: 0.4 kg, centre 0.15 m below the shoulder, 0.3 m to
     the elbow, inertia 0.003 kg m^2 about its centre (y); lower: 0.3 kg,
     centre 0.12 m below the elbow, inertia 0.002 kg m^2. q = 0 hangs
     straight down; elbow.q is relative to the upper link. -->
<robot name="double_pendulum">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 -0.15"/>
      <mass value="0.4"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0 0 -0.12"/>
      <mass value="0.3"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 1"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="0 0 -0.3"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
