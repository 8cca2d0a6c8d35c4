<?xml version="1.0"?>
<!-- Double inverted pendulum on a cart: a mechanism that needs no code, only this file
     (bb.UrdfPlant loads it; the slider is actuated through its <transmission>).

     cart   0.5 kg on a prismatic joint "slider" along +x, viscous damping 0.1 N s/m,
            stops at +-5 m, force clamped to 100 N
     pole1  uniform rod, 0.2 kg, 0.6 m long (centre of mass 0.3 m up, 0.2 * 0.6^2 / 12 =
            0.006 kg m^2 about it): the cart-pole's pendulum; hinge "hinge1" on the cart
     pole2  uniform rod, 0.1 kg, 0.4 m long (centre of mass 0.2 m up, 0.1 * 0.4^2 / 12 =
            0.0013333 kg m^2 about it); hinge "hinge2" at the top of pole1
     Both hinges turn about +y with damping 0.001 N m s/rad: hinge1.q is the lower pole's angle
     from the upright, hinge2.q the upper pole's angle relative to the lower one, both positive
     tipping the pole towards +x; q = 0 is both poles upright. The rods' inertia about their own
     axes (a 5 mm radius) never enters the planar motion; ODE needs it positive. -->
<robot name="double_pendulum_cart">
  <link name="rail"/>
  <link name="cart">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <!-- a 0.2 x 0.1 x 0.05 m box -->
      <inertia ixx="0.00052083" ixy="0" ixz="0" iyy="0.00177083" iyz="0" izz="0.00208333"/>
    </inertial>
  </link>
  <link name="pole1">
    <inertial>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0000025"/>
    </inertial>
  </link>
  <link name="pole2">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0013333333333333333" ixy="0" ixz="0" iyy="0.0013333333333333333" iyz="0"
               izz="0.00000125"/>
    </inertial>
  </link>
  <joint name="slider" type="prismatic">
    <parent link="rail"/>
    <child link="cart"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-5" upper="5" effort="100" velocity="100"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <joint name="hinge1" type="continuous">
    <parent link="cart"/>
    <child link="pole1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <joint name="hinge2" type="continuous">
    <parent link="pole1"/>
    <child link="pole2"/>
    <origin xyz="0 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>
  <transmission name="cart_drive">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="slider">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="cart_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
