<?xml version="1.0"?>
<!-- A prismatic + revolute chain: a cart on a rail, an arm on the cart,
     a forearm on the arm with an oblique axis, and a tool fixed to it. -->
<robot name="chain">
  <link name="rail"/>
  <link name="cart">
    <inertial>
      <origin xyz="0.01 0 0.02"/>
      <mass value="1.2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0.1 0.2 0.3"/>
      <mass value="0.3"/>
      <inertia ixx="0.004" ixy="0.0001" ixz="0" iyy="0.005" iyz="0.0002" izz="0.001"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.05 0 0.1"/>
      <mass value="0.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0.02 0.05"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="x" type="prismatic">
    <parent link="rail"/>
    <child link="cart"/>
    <origin xyz="0 0 0.5" rpy="0 0 0.4"/>
    <axis xyz="1 0 0"/>
    <limit effort="20" velocity="5" lower="-2" upper="2"/>
  </joint>
  <joint name="shoulder" type="continuous">
    <parent link="cart"/>
    <child link="arm"/>
    <origin xyz="0.1 0 0.05" rpy="0 0.3 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="arm"/>
    <child link="forearm"/>
    <origin xyz="0 0.05 0.4" rpy="0.5 0 -0.2"/>
    <axis xyz="0.6 0 0.8"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="forearm"/>
    <child link="tool"/>
    <origin xyz="0.02 0 0.2" rpy="0 0.7 0"/>
  </joint>
</robot>
