<?xml version="1.0"?>
<!-- Parallel-jaw gripper authored for egbench: two prismatic fingers closing along y. Boxes only.
     Units: metres, radians, kilograms. -->
<robot name="parallel_jaw">
  <link name="palm">
    <inertial><origin xyz="0 0 0.015"/><mass value="0.4"/><inertia ixx="5e-4" iyy="2e-4" izz="5e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><box size="0.04 0.13 0.03"/></geometry></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><box size="0.04 0.13 0.03"/></geometry></collision>
  </link>
  <joint name="left_slide" type="prismatic">
    <parent link="palm"/><child link="left_finger"/>
    <origin xyz="0 0.05 0.03"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.045" effort="20" velocity="0.2"/>
  </joint>
  <link name="left_finger">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.05"/><inertia ixx="2e-5" iyy="2e-5" izz="5e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.025 0.01 0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.025 0.01 0.06"/></geometry></collision>
  </link>
  <joint name="right_slide" type="prismatic">
    <parent link="palm"/><child link="right_finger"/>
    <origin xyz="0 -0.05 0.03"/><axis xyz="0 1 0"/><limit lower="0" upper="0.045" effort="20" velocity="0.2"/>
  </joint>
  <link name="right_finger">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.05"/><inertia ixx="2e-5" iyy="2e-5" izz="5e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.025 0.01 0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.025 0.01 0.06"/></geometry></collision>
  </link>
</robot>
