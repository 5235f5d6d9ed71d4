<?xml version="1.0"?>
<!-- four_finger: an Allegro-like four-finger hand (index, middle, ring + an opposing thumb), authored for egbench
     from published Allegro dimensions (see README.md). Boxes only; nothing is copied from a third-party model.
     Finger frames: x = outward from the palm centre, z = along the finger; flexion about -y curls a finger
     inward, towards the opposite side. Units: metres, radians, kilograms. -->
<robot name="four_finger">
  <link name="palm">
    <inertial><origin xyz="0 0 0.015"/><mass value="0.4"/><inertia ixx="3.633e-04" iyy="3.633e-04" izz="6.667e-04" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><box size="0.1 0.1 0.03"/></geometry></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><box size="0.1 0.1 0.03"/></geometry></collision>
  </link>

  <!-- index: base turned 0.3 rad towards the middle finger (toe-in); abduction about its own axis, positive turns it further in -->
  <joint name="index_abd" type="revolute">
    <parent link="palm"/><child link="index_base"/>
    <origin xyz="-0.04 0.04 0.03" rpy="0 0 1.87079633"/><axis xyz="0 0 1"/><limit lower="-0.47" upper="0.47" effort="10" velocity="3"/>
  </joint>
  <link name="index_base">
    <inertial><origin xyz="0 0 0.0082"/><mass value="0.01"/><inertia ixx="8.543e-07" iyy="5.443e-07" izz="9.503e-07" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0082"/><geometry><box size="0.0196 0.0275 0.0164"/></geometry></visual>
    <collision><origin xyz="0 0 0.0082"/><geometry><box size="0.0196 0.0275 0.0164"/></geometry></collision>
  </link>
  <joint name="index_j1" type="revolute">
    <parent link="index_base"/><child link="index_prox"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.196" upper="1.61" effort="10" velocity="3"/>
  </joint>
  <link name="index_prox">
    <inertial><origin xyz="0 0 0.027"/><mass value="0.04"/><inertia ixx="1.224e-05" iyy="1.100e-05" izz="3.801e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.027"/><geometry><box size="0.0196 0.0275 0.054"/></geometry></visual>
    <collision><origin xyz="0 0 0.027"/><geometry><box size="0.0196 0.0275 0.054"/></geometry></collision>
  </link>
  <joint name="index_j2" type="revolute">
    <parent link="index_prox"/><child link="index_med"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.174" upper="1.709" effort="10" velocity="3"/>
  </joint>
  <link name="index_med">
    <inertial><origin xyz="0 0 0.019"/><mass value="0.03"/><inertia ixx="5.501e-06" iyy="4.570e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.019"/><geometry><box size="0.0196 0.0275 0.038"/></geometry></visual>
    <collision><origin xyz="0 0 0.019"/><geometry><box size="0.0196 0.0275 0.038"/></geometry></collision>
  </link>
  <joint name="index_j3" type="revolute">
    <parent link="index_med"/><child link="index_dist"/>
    <origin xyz="0 0 0.038" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.227" upper="1.618" effort="10" velocity="3"/>
  </joint>
  <link name="index_dist">
    <inertial><origin xyz="0 0 0.022"/><mass value="0.03"/><inertia ixx="6.731e-06" iyy="5.800e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></visual>
    <collision><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></collision>
  </link>

  <!-- middle: fixed base, facing the thumb -->
  <joint name="middle_mount" type="fixed">
    <parent link="palm"/><child link="middle_base"/>
    <origin xyz="0 0.04 0.03" rpy="0 0 1.57079633"/>
  </joint>
  <link name="middle_base">
    <inertial><origin xyz="0 0 0.0082"/><mass value="0.01"/><inertia ixx="8.543e-07" iyy="5.443e-07" izz="9.503e-07" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0082"/><geometry><box size="0.0196 0.0275 0.0164"/></geometry></visual>
    <collision><origin xyz="0 0 0.0082"/><geometry><box size="0.0196 0.0275 0.0164"/></geometry></collision>
  </link>
  <joint name="middle_j1" type="revolute">
    <parent link="middle_base"/><child link="middle_prox"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.196" upper="1.61" effort="10" velocity="3"/>
  </joint>
  <link name="middle_prox">
    <inertial><origin xyz="0 0 0.027"/><mass value="0.04"/><inertia ixx="1.224e-05" iyy="1.100e-05" izz="3.801e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.027"/><geometry><box size="0.0196 0.0275 0.054"/></geometry></visual>
    <collision><origin xyz="0 0 0.027"/><geometry><box size="0.0196 0.0275 0.054"/></geometry></collision>
  </link>
  <joint name="middle_j2" type="revolute">
    <parent link="middle_prox"/><child link="middle_med"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.174" upper="1.709" effort="10" velocity="3"/>
  </joint>
  <link name="middle_med">
    <inertial><origin xyz="0 0 0.019"/><mass value="0.03"/><inertia ixx="5.501e-06" iyy="4.570e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.019"/><geometry><box size="0.0196 0.0275 0.038"/></geometry></visual>
    <collision><origin xyz="0 0 0.019"/><geometry><box size="0.0196 0.0275 0.038"/></geometry></collision>
  </link>
  <joint name="middle_j3" type="revolute">
    <parent link="middle_med"/><child link="middle_dist"/>
    <origin xyz="0 0 0.038" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.227" upper="1.618" effort="10" velocity="3"/>
  </joint>
  <link name="middle_dist">
    <inertial><origin xyz="0 0 0.022"/><mass value="0.03"/><inertia ixx="6.731e-06" iyy="5.800e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></visual>
    <collision><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></collision>
  </link>

  <!-- ring: mirror of the index (toe-in and abduction axis mirrored); positive turns it towards the middle finger -->
  <joint name="ring_abd" type="revolute">
    <parent link="palm"/><child link="ring_base"/>
    <origin xyz="0.04 0.04 0.03" rpy="0 0 1.27079633"/><axis xyz="0 0 -1"/><limit lower="-0.47" upper="0.47" effort="10" velocity="3"/>
  </joint>
  <link name="ring_base">
    <inertial><origin xyz="0 0 0.0082"/><mass value="0.01"/><inertia ixx="8.543e-07" iyy="5.443e-07" izz="9.503e-07" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0082"/><geometry><box size="0.0196 0.0275 0.0164"/></geometry></visual>
    <collision><origin xyz="0 0 0.0082"/><geometry><box size="0.0196 0.0275 0.0164"/></geometry></collision>
  </link>
  <joint name="ring_j1" type="revolute">
    <parent link="ring_base"/><child link="ring_prox"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.196" upper="1.61" effort="10" velocity="3"/>
  </joint>
  <link name="ring_prox">
    <inertial><origin xyz="0 0 0.027"/><mass value="0.04"/><inertia ixx="1.224e-05" iyy="1.100e-05" izz="3.801e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.027"/><geometry><box size="0.0196 0.0275 0.054"/></geometry></visual>
    <collision><origin xyz="0 0 0.027"/><geometry><box size="0.0196 0.0275 0.054"/></geometry></collision>
  </link>
  <joint name="ring_j2" type="revolute">
    <parent link="ring_prox"/><child link="ring_med"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.174" upper="1.709" effort="10" velocity="3"/>
  </joint>
  <link name="ring_med">
    <inertial><origin xyz="0 0 0.019"/><mass value="0.03"/><inertia ixx="5.501e-06" iyy="4.570e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.019"/><geometry><box size="0.0196 0.0275 0.038"/></geometry></visual>
    <collision><origin xyz="0 0 0.019"/><geometry><box size="0.0196 0.0275 0.038"/></geometry></collision>
  </link>
  <joint name="ring_j3" type="revolute">
    <parent link="ring_med"/><child link="ring_dist"/>
    <origin xyz="0 0 0.038" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.227" upper="1.618" effort="10" velocity="3"/>
  </joint>
  <link name="ring_dist">
    <inertial><origin xyz="0 0 0.022"/><mass value="0.03"/><inertia ixx="6.731e-06" iyy="5.800e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></visual>
    <collision><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></collision>
  </link>

  <!-- thumb: opposite the middle finger; the opposition joint turns it about its own axis, aiming its curl along the finger row -->
  <joint name="thumb_opp" type="revolute">
    <parent link="palm"/><child link="thumb_base"/>
    <origin xyz="0 -0.04 0.03" rpy="0 0 -1.57079633"/><axis xyz="0 0 1"/><limit lower="-0.57" upper="0.57" effort="10" velocity="3"/>
  </joint>
  <link name="thumb_base">
    <inertial><origin xyz="0 0 0.00885"/><mass value="0.01"/><inertia ixx="8.913e-07" iyy="5.812e-07" izz="9.503e-07" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.00885"/><geometry><box size="0.0196 0.0275 0.0177"/></geometry></visual>
    <collision><origin xyz="0 0 0.00885"/><geometry><box size="0.0196 0.0275 0.0177"/></geometry></collision>
  </link>
  <joint name="thumb_j1" type="revolute">
    <parent link="thumb_base"/><child link="thumb_prox"/>
    <origin xyz="0 0 0.0177" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.196" upper="1.61" effort="10" velocity="3"/>
  </joint>
  <link name="thumb_prox">
    <inertial><origin xyz="0 0 0.01995"/><mass value="0.03"/><inertia ixx="5.871e-06" iyy="4.940e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.01995"/><geometry><box size="0.0196 0.0275 0.0399"/></geometry></visual>
    <collision><origin xyz="0 0 0.01995"/><geometry><box size="0.0196 0.0275 0.0399"/></geometry></collision>
  </link>
  <joint name="thumb_j2" type="revolute">
    <parent link="thumb_prox"/><child link="thumb_med"/>
    <origin xyz="0 0 0.0399" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.174" upper="1.709" effort="10" velocity="3"/>
  </joint>
  <link name="thumb_med">
    <inertial><origin xyz="0 0 0.0257"/><mass value="0.04"/><inertia ixx="1.133e-05" iyy="1.009e-05" izz="3.801e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0257"/><geometry><box size="0.0196 0.0275 0.0514"/></geometry></visual>
    <collision><origin xyz="0 0 0.0257"/><geometry><box size="0.0196 0.0275 0.0514"/></geometry></collision>
  </link>
  <joint name="thumb_j3" type="revolute">
    <parent link="thumb_med"/><child link="thumb_dist"/>
    <origin xyz="0 0 0.0514" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.227" upper="1.618" effort="10" velocity="3"/>
  </joint>
  <link name="thumb_dist">
    <inertial><origin xyz="0 0 0.022"/><mass value="0.03"/><inertia ixx="6.731e-06" iyy="5.800e-06" izz="2.851e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></visual>
    <collision><origin xyz="0 0 0.022"/><geometry><box size="0.0196 0.0275 0.044"/></geometry></collision>
  </link>
</robot>
