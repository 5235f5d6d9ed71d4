<?xml version="1.0"?>
<!-- BarrettHand BH8-280, simplified: authored for egbench from the published kinematics (DESIGN §2 and the
     ROS barrett description's joint table). Boxes only. Finger frames: x = outward from the palm, z = up at
     zero; flexion about -y lifts a finger from flat (0) through upright (pi/2) to curled over the palm.
     Units: metres, radians, kilograms. -->
<robot name="barrett_bh8_280">
  <link name="palm">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.5"/><inertia ixx="6e-4" iyy="6e-4" izz="8e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.09 0.09 0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.09 0.09 0.06"/></geometry></collision>
  </link>
  <joint name="f1_spread" type="revolute">
    <parent link="palm"/><child link="f1_prox"/>
    <origin xyz="-0.025 0 0.0252" rpy="0 0 -1.5707963"/>
    <axis xyz="0 0 -1"/><limit lower="0" upper="3.1415927" effort="5" velocity="2"/>
  </joint>
  <link name="f1_prox">
    <inertial><origin xyz="0.025 0 0.017"/><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.03 0 0.017" rpy="0 0 0"/><geometry><box size="0.04 0.024 0.034"/></geometry></visual>
    <collision><origin xyz="0.03 0 0.017" rpy="0 0 0"/><geometry><box size="0.04 0.024 0.034"/></geometry></collision>
  </link>
  <joint name="f1_medial" type="revolute">
    <parent link="f1_prox"/><child link="f1_med"/>
    <origin xyz="0.05 0 0.0339"/><axis xyz="0 -1 0"/><limit lower="0" upper="2.443" effort="5" velocity="2"/>
  </joint>
  <link name="f1_med">
    <inertial><origin xyz="0.035 0 0.0015"/><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.035 0 0.0015" rpy="0 0 0"/><geometry><box size="0.07 0.024 0.02"/></geometry></visual>
    <collision><origin xyz="0.035 0 0.0015" rpy="0 0 0"/><geometry><box size="0.07 0.024 0.02"/></geometry></collision>
  </link>
  <joint name="f1_distal" type="revolute">
    <parent link="f1_med"/><child link="f1_dist"/>
    <origin xyz="0.069936 0 0.003" rpy="0 -0.68 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.84" effort="5" velocity="2"/>
  </joint>
  <link name="f1_dist">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.03"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.022 0.02"/></geometry></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.022 0.02"/></geometry></collision>
  </link>
  <joint name="f2_spread" type="revolute">
    <parent link="palm"/><child link="f2_prox"/>
    <origin xyz="0.025 0 0.0252" rpy="0 0 -1.5707963"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="3.1415927" effort="5" velocity="2"/>
  </joint>
  <link name="f2_prox">
    <inertial><origin xyz="0.025 0 0.017"/><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.03 0 0.017" rpy="0 0 0"/><geometry><box size="0.04 0.024 0.034"/></geometry></visual>
    <collision><origin xyz="0.03 0 0.017" rpy="0 0 0"/><geometry><box size="0.04 0.024 0.034"/></geometry></collision>
  </link>
  <joint name="f2_medial" type="revolute">
    <parent link="f2_prox"/><child link="f2_med"/>
    <origin xyz="0.05 0 0.0339"/><axis xyz="0 -1 0"/><limit lower="0" upper="2.443" effort="5" velocity="2"/>
  </joint>
  <link name="f2_med">
    <inertial><origin xyz="0.035 0 0.0015"/><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.035 0 0.0015" rpy="0 0 0"/><geometry><box size="0.07 0.024 0.02"/></geometry></visual>
    <collision><origin xyz="0.035 0 0.0015" rpy="0 0 0"/><geometry><box size="0.07 0.024 0.02"/></geometry></collision>
  </link>
  <joint name="f2_distal" type="revolute">
    <parent link="f2_med"/><child link="f2_dist"/>
    <origin xyz="0.069936 0 0.003" rpy="0 -0.68 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.84" effort="5" velocity="2"/>
  </joint>
  <link name="f2_dist">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.03"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.022 0.02"/></geometry></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.022 0.02"/></geometry></collision>
  </link>
  <joint name="f3_base" type="fixed">
    <parent link="palm"/><child link="f3_prox"/>
    <origin xyz="0 0 0.0252" rpy="0 0 1.5707963"/>
  </joint>
  <link name="f3_prox">
    <inertial><origin xyz="0.025 0 0.017"/><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.03 0 0.017" rpy="0 0 0"/><geometry><box size="0.04 0.024 0.034"/></geometry></visual>
    <collision><origin xyz="0.03 0 0.017" rpy="0 0 0"/><geometry><box size="0.04 0.024 0.034"/></geometry></collision>
  </link>
  <joint name="f3_medial" type="revolute">
    <parent link="f3_prox"/><child link="f3_med"/>
    <origin xyz="0.05 0 0.0339"/><axis xyz="0 -1 0"/><limit lower="0" upper="2.443" effort="5" velocity="2"/>
  </joint>
  <link name="f3_med">
    <inertial><origin xyz="0.035 0 0.0015"/><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.035 0 0.0015" rpy="0 0 0"/><geometry><box size="0.07 0.024 0.02"/></geometry></visual>
    <collision><origin xyz="0.035 0 0.0015" rpy="0 0 0"/><geometry><box size="0.07 0.024 0.02"/></geometry></collision>
  </link>
  <joint name="f3_distal" type="revolute">
    <parent link="f3_med"/><child link="f3_dist"/>
    <origin xyz="0.069936 0 0.003" rpy="0 -0.68 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.84" effort="5" velocity="2"/>
  </joint>
  <link name="f3_dist">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.03"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.022 0.02"/></geometry></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.022 0.02"/></geometry></collision>
  </link>
</robot>
