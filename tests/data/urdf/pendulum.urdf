<?xml version="1.0"?>
<!-- A pendulum: a bob of 0.5 kg, 0.4 m below a hinge. The joint frame is
     turned 90 degrees about x, so its z axis (the hinge axis) is the
     world's -y; the bob hangs along the world's -z, which is the child
     frame's -y. Inertia about the hinge axis at the bob's centre: izz. -->
<robot name="pendulum">
  <link name="base"/>
  <link name="bob">
    <inertial>
      <origin xyz="0 -0.4 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="swing" type="continuous">
    <parent link="base"/>
    <child link="bob"/>
    <origin xyz="0 0 1.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <transmission name="swing_drive">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="swing"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="swing_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
