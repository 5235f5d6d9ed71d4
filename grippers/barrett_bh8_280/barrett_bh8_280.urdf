<?xml version="1.0"?>
<!-- BarrettHand BH8-280, simplified: authored for egbench from the published kinematics (DESIGN §2).
     Boxes only. Finger frames: x = outward from the palm centre, z = along the finger, flexion about -y
     tilts the finger inward. Units: metres, radians, kilograms. -->
<robot name="barrett_bh8_280">
  <link name="palm">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.5"/><inertia ixx="6e-4" iyy="6e-4" izz="8e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02075"/><geometry><box size="0.09 0.12 0.0415"/></geometry></visual>
    <collision><origin xyz="0 0 0.02075"/><geometry><box size="0.09 0.12 0.0415"/></geometry></collision>
  </link>

  <!-- finger 1: spread about +z at x = -0.025 -->
  <joint name="f1_spread" type="revolute">
    <parent link="palm"/><child link="f1_prox"/>
    <origin xyz="-0.025 0 0.0415" rpy="0 0 1.5707963"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="3.1415927" effort="5" velocity="2"/>
  </joint>
  <link name="f1_prox">
    <inertial><origin xyz="0.025 0 0.01"/><mass value="0.05"/><inertia ixx="2e-5" iyy="2e-5" izz="2e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.025 0 0.01"/><geometry><box size="0.05 0.024 0.02"/></geometry></visual>
    <collision><origin xyz="0.025 0 0.01"/><geometry><box size="0.05 0.024 0.02"/></geometry></collision>
  </link>
  <joint name="f1_medial" type="revolute">
    <parent link="f1_prox"/><child link="f1_med"/>
    <origin xyz="0.05 0 0.02"/><axis xyz="0 -1 0"/><limit lower="0" upper="2.443" effort="5" velocity="2"/>
  </joint>
  <link name="f1_med">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.05"/><inertia ixx="2e-5" iyy="2e-5" izz="5e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.024 0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.024 0.07"/></geometry></collision>
  </link>
  <joint name="f1_distal" type="revolute">
    <parent link="f1_med"/><child link="f1_dist"/>
    <origin xyz="0 0 0.07"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.838" effort="5" velocity="2"/>
  </joint>
  <link name="f1_dist">
    <inertial><origin xyz="0 0 0.025"/><mass value="0.03"/><inertia ixx="8e-6" iyy="8e-6" izz="3e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.025"/><geometry><box size="0.02 0.022 0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><box size="0.02 0.022 0.05"/></geometry></collision>
  </link>

  <!-- finger 2: mirror of finger 1 at x = +0.025, spread about -z -->
  <joint name="f2_spread" type="revolute">
    <parent link="palm"/><child link="f2_prox"/>
    <origin xyz="0.025 0 0.0415" rpy="0 0 1.5707963"/>
    <axis xyz="0 0 -1"/><limit lower="0" upper="3.1415927" effort="5" velocity="2"/>
  </joint>
  <link name="f2_prox">
    <inertial><origin xyz="0.025 0 0.01"/><mass value="0.05"/><inertia ixx="2e-5" iyy="2e-5" izz="2e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.025 0 0.01"/><geometry><box size="0.05 0.024 0.02"/></geometry></visual>
    <collision><origin xyz="0.025 0 0.01"/><geometry><box size="0.05 0.024 0.02"/></geometry></collision>
  </link>
  <joint name="f2_medial" type="revolute">
    <parent link="f2_prox"/><child link="f2_med"/>
    <origin xyz="0.05 0 0.02"/><axis xyz="0 -1 0"/><limit lower="0" upper="2.443" effort="5" velocity="2"/>
  </joint>
  <link name="f2_med">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.05"/><inertia ixx="2e-5" iyy="2e-5" izz="5e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.024 0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.024 0.07"/></geometry></collision>
  </link>
  <joint name="f2_distal" type="revolute">
    <parent link="f2_med"/><child link="f2_dist"/>
    <origin xyz="0 0 0.07"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.838" effort="5" velocity="2"/>
  </joint>
  <link name="f2_dist">
    <inertial><origin xyz="0 0 0.025"/><mass value="0.03"/><inertia ixx="8e-6" iyy="8e-6" izz="3e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.025"/><geometry><box size="0.02 0.022 0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><box size="0.02 0.022 0.05"/></geometry></collision>
  </link>

  <!-- finger 3: fixed base at y = -0.05, facing fingers 1 and 2 -->
  <joint name="f3_base" type="fixed">
    <parent link="palm"/><child link="f3_prox"/>
    <origin xyz="0 -0.05 0.0415" rpy="0 0 -1.5707963"/>
  </joint>
  <link name="f3_prox">
    <inertial><origin xyz="0 0 0.01"/><mass value="0.02"/><inertia ixx="5e-6" iyy="5e-6" izz="5e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.01"/><geometry><box size="0.02 0.024 0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.01"/><geometry><box size="0.02 0.024 0.02"/></geometry></collision>
  </link>
  <joint name="f3_medial" type="revolute">
    <parent link="f3_prox"/><child link="f3_med"/>
    <origin xyz="0 0 0.02"/><axis xyz="0 -1 0"/><limit lower="0" upper="2.443" effort="5" velocity="2"/>
  </joint>
  <link name="f3_med">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.05"/><inertia ixx="2e-5" iyy="2e-5" izz="5e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.024 0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.024 0.07"/></geometry></collision>
  </link>
  <joint name="f3_distal" type="revolute">
    <parent link="f3_med"/><child link="f3_dist"/>
    <origin xyz="0 0 0.07"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.838" effort="5" velocity="2"/>
  </joint>
  <link name="f3_dist">
    <inertial><origin xyz="0 0 0.025"/><mass value="0.03"/><inertia ixx="8e-6" iyy="8e-6" izz="3e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.025"/><geometry><box size="0.02 0.022 0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><box size="0.02 0.022 0.05"/></geometry></collision>
  </link>
</robot>
