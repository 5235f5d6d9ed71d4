<?xml version="1.0"?>
<!-- Robotiq 3-Finger Adaptive Gripper, simplified: authored for egbench from published kinematics (README.md).
     Boxes only; nothing copied from a third-party description. Palm: +z is the approach axis, the face is at
     z = 0.0508, fingers 1 and 2 at x = -0.0455, y = -/+0.036, the middle finger (3) at x = +0.0455, y = 0.
     Finger frames: x = outward, z = along the finger; flexion about -y curls the finger inward.
     Units: metres, radians, kilograms. -->
<robot name="robotiq_3f">
  <link name="palm">
    <inertial><origin xyz="0 0 -0.0016" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="2.324e-03" iyy="2.367e-03" izz="2.860e-03" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.0016" rpy="0 0 0"/><geometry><box size="0.132 0.13 0.1048"/></geometry></visual>
    <collision><origin xyz="0 0 -0.0016" rpy="0 0 0"/><geometry><box size="0.132 0.13 0.1048"/></geometry></collision>
  </link>

  <!-- finger 1 -->
  <joint name="f1_scissor" type="revolute">
    <parent link="palm"/><child link="f1_base"/>
    <origin xyz="-0.0455 -0.036 0.0214" rpy="0 0 3.1415927"/><axis xyz="0 0 -1"/><limit lower="-0.1784" upper="0.192" effort="10" velocity="2"/>
  </joint>
  <link name="f1_base">
    <inertial><origin xyz="0 0 0.01" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="5.417e-06" iyy="5.417e-06" izz="7.500e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.02"/></geometry></collision>
  </link>
  <joint name="f1_j1" type="revolute">
    <parent link="f1_base"/><child link="f1_prox"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="1.2218" effort="10" velocity="2"/>
  </joint>
  <link name="f1_prox">
    <inertial><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><mass value="0.08"/><inertia ixx="2.789e-05" iyy="2.573e-05" izz="9.840e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><geometry><box size="0.024 0.03 0.057306"/></geometry></visual>
    <collision><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><geometry><box size="0.024 0.03 0.057306"/></geometry></collision>
  </link>
  <joint name="f1_j2" type="revolute">
    <parent link="f1_prox"/><child link="f1_med"/>
    <origin xyz="0.028 0 0.05" rpy="0 0.52 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="1.5708" effort="10" velocity="2"/>
  </joint>
  <link name="f1_med">
    <inertial><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1.009e-05" iyy="8.738e-06" izz="6.150e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.039"/></geometry></visual>
    <collision><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.039"/></geometry></collision>
  </link>
  <joint name="f1_j3" type="revolute">
    <parent link="f1_med"/><child link="f1_dist"/>
    <origin xyz="0 0 0.039" rpy="0 -0.52 0"/><axis xyz="0 -1 0"/><limit lower="-1.2217" upper="0" effort="10" velocity="2"/>
  </joint>
  <link name="f1_dist">
    <inertial><origin xyz="0.003 0 0.019" rpy="0 0 0"/><mass value="0.03"/><inertia ixx="5.860e-06" iyy="5.050e-06" izz="3.690e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.003 0 0.019" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.038"/></geometry></visual>
    <collision><origin xyz="0.003 0 0.019" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.038"/></geometry></collision>
  </link>

  <!-- finger 2 -->
  <joint name="f2_scissor" type="revolute">
    <parent link="palm"/><child link="f2_base"/>
    <origin xyz="-0.0455 0.036 0.0214" rpy="0 0 3.1415927"/><axis xyz="0 0 1"/><limit lower="-0.1784" upper="0.192" effort="10" velocity="2"/>
  </joint>
  <link name="f2_base">
    <inertial><origin xyz="0 0 0.01" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="5.417e-06" iyy="5.417e-06" izz="7.500e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.02"/></geometry></collision>
  </link>
  <joint name="f2_j1" type="revolute">
    <parent link="f2_base"/><child link="f2_prox"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="1.2218" effort="10" velocity="2"/>
  </joint>
  <link name="f2_prox">
    <inertial><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><mass value="0.08"/><inertia ixx="2.789e-05" iyy="2.573e-05" izz="9.840e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><geometry><box size="0.024 0.03 0.057306"/></geometry></visual>
    <collision><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><geometry><box size="0.024 0.03 0.057306"/></geometry></collision>
  </link>
  <joint name="f2_j2" type="revolute">
    <parent link="f2_prox"/><child link="f2_med"/>
    <origin xyz="0.028 0 0.05" rpy="0 0.52 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="1.5708" effort="10" velocity="2"/>
  </joint>
  <link name="f2_med">
    <inertial><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1.009e-05" iyy="8.738e-06" izz="6.150e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.039"/></geometry></visual>
    <collision><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.039"/></geometry></collision>
  </link>
  <joint name="f2_j3" type="revolute">
    <parent link="f2_med"/><child link="f2_dist"/>
    <origin xyz="0 0 0.039" rpy="0 -0.52 0"/><axis xyz="0 -1 0"/><limit lower="-1.2217" upper="0" effort="10" velocity="2"/>
  </joint>
  <link name="f2_dist">
    <inertial><origin xyz="0.003 0 0.019" rpy="0 0 0"/><mass value="0.03"/><inertia ixx="5.860e-06" iyy="5.050e-06" izz="3.690e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.003 0 0.019" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.038"/></geometry></visual>
    <collision><origin xyz="0.003 0 0.019" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.038"/></geometry></collision>
  </link>

  <!-- finger 3 -->
  <joint name="f3_base" type="fixed">
    <parent link="palm"/><child link="f3_base"/>
    <origin xyz="0.0455 0 0.0214" rpy="0 0 0"/>
  </joint>
  <link name="f3_base">
    <inertial><origin xyz="0 0 0.01" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="5.417e-06" iyy="5.417e-06" izz="7.500e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.02"/></geometry></collision>
  </link>
  <joint name="f3_j1" type="revolute">
    <parent link="f3_base"/><child link="f3_prox"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="1.2218" effort="10" velocity="2"/>
  </joint>
  <link name="f3_prox">
    <inertial><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><mass value="0.08"/><inertia ixx="2.789e-05" iyy="2.573e-05" izz="9.840e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><geometry><box size="0.024 0.03 0.057306"/></geometry></visual>
    <collision><origin xyz="0.016618 0 0.023534" rpy="0 0.51048832 0"/><geometry><box size="0.024 0.03 0.057306"/></geometry></collision>
  </link>
  <joint name="f3_j2" type="revolute">
    <parent link="f3_prox"/><child link="f3_med"/>
    <origin xyz="0.028 0 0.05" rpy="0 0.52 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="1.5708" effort="10" velocity="2"/>
  </joint>
  <link name="f3_med">
    <inertial><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1.009e-05" iyy="8.738e-06" izz="6.150e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.039"/></geometry></visual>
    <collision><origin xyz="0.003 0 0.0195" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.039"/></geometry></collision>
  </link>
  <joint name="f3_j3" type="revolute">
    <parent link="f3_med"/><child link="f3_dist"/>
    <origin xyz="0 0 0.039" rpy="0 -0.52 0"/><axis xyz="0 -1 0"/><limit lower="-1.2217" upper="0" effort="10" velocity="2"/>
  </joint>
  <link name="f3_dist">
    <inertial><origin xyz="0.003 0 0.019" rpy="0 0 0"/><mass value="0.03"/><inertia ixx="5.860e-06" iyy="5.050e-06" izz="3.690e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.003 0 0.019" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.038"/></geometry></visual>
    <collision><origin xyz="0.003 0 0.019" rpy="0 0 0"/><geometry><box size="0.024 0.03 0.038"/></geometry></collision>
  </link>
</robot>
