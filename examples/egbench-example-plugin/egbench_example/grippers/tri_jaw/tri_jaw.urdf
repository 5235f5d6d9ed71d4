<?xml version="1.0"?>
<!-- tri_jaw: a three-jaw centric gripper authored for the egbench example plugin (see README.md).
     Boxes only. Three prismatic fingers at 120 degrees slide towards the palm axis, driven by one actuator.
     Finger frames: x = radially outward, z = along the finger (the approach axis). Units: metres, radians,
     kilograms. -->
<robot name="tri_jaw">
  <link name="palm">
    <inertial><origin xyz="0 0 0.015"/><mass value="0.4"/><inertia ixx="6.8e-4" iyy="6.8e-4" izz="1.3e-3" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><box size="0.06 0.06 0.03"/></geometry></visual>
    <visual><origin xyz="0.045 0 0.015"/><geometry><box size="0.05 0.03 0.03"/></geometry></visual>
    <visual><origin xyz="-0.0225 0.038971 0.015" rpy="0 0 2.0943951"/><geometry><box size="0.05 0.03 0.03"/></geometry></visual>
    <visual><origin xyz="-0.0225 -0.038971 0.015" rpy="0 0 -2.0943951"/><geometry><box size="0.05 0.03 0.03"/></geometry></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><box size="0.06 0.06 0.03"/></geometry></collision>
    <collision><origin xyz="0.045 0 0.015"/><geometry><box size="0.05 0.03 0.03"/></geometry></collision>
    <collision><origin xyz="-0.0225 0.038971 0.015" rpy="0 0 2.0943951"/><geometry><box size="0.05 0.03 0.03"/></geometry></collision>
    <collision><origin xyz="-0.0225 -0.038971 0.015" rpy="0 0 -2.0943951"/><geometry><box size="0.05 0.03 0.03"/></geometry></collision>
  </link>

  <!-- finger 1: at 0 degrees about +z -->
  <joint name="f1_slide" type="prismatic">
    <parent link="palm"/><child link="f1_finger"/>
    <origin xyz="0.06 0 0.03"/><axis xyz="-1 0 0"/><limit lower="0" upper="0.045" effort="20" velocity="0.2"/>
  </joint>
  <link name="f1_finger">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.04"/><inertia ixx="1.8e-5" iyy="1.7e-5" izz="2.6e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.012 0.025 0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.012 0.025 0.07"/></geometry></collision>
  </link>

  <!-- finger 2: at 120 degrees about +z -->
  <joint name="f2_slide" type="prismatic">
    <parent link="palm"/><child link="f2_finger"/>
    <origin xyz="-0.03 0.0519615 0.03" rpy="0 0 2.0943951"/><axis xyz="-1 0 0"/><limit lower="0" upper="0.045" effort="20" velocity="0.2"/>
  </joint>
  <link name="f2_finger">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.04"/><inertia ixx="1.8e-5" iyy="1.7e-5" izz="2.6e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.012 0.025 0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.012 0.025 0.07"/></geometry></collision>
  </link>

  <!-- finger 3: at 240 degrees about +z -->
  <joint name="f3_slide" type="prismatic">
    <parent link="palm"/><child link="f3_finger"/>
    <origin xyz="-0.03 -0.0519615 0.03" rpy="0 0 -2.0943951"/><axis xyz="-1 0 0"/><limit lower="0" upper="0.045" effort="20" velocity="0.2"/>
  </joint>
  <link name="f3_finger">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.04"/><inertia ixx="1.8e-5" iyy="1.7e-5" izz="2.6e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.012 0.025 0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.012 0.025 0.07"/></geometry></collision>
  </link>
</robot>
