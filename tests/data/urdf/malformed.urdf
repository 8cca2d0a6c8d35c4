<?xml version="1.0"?>
<robot name="broken">
  <link name="a"/>
  <link name="b">
    <inertial><mass value="1"/>
  </link>
</robot>
