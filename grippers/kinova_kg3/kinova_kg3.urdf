<?xml version="1.0"?>
<!-- Kinova KG-3 (Jaco2 3-finger hand), simplified: authored for egbench from the published kinematics (README.md).
     Boxes only. The palm faces +z; finger bases lie on the palm's top face. Finger frames: z = flexion axis,
     x = along the finger, +y = the inner (pad) side; positive flexion closes the finger. Finger 1 is the thumb,
     opposing fingers 2 and 3. Units: metres, radians, kilograms. -->
<robot name="kinova_kg3">
  <link name="palm">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.4"/><inertia ixx="0.000246" iyy="0.000217" izz="0.000356" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><box size="0.07 0.076 0.04"/></geometry></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.07 0.076 0.04"/></geometry></collision>
  </link>

  <!-- finger 1 (thumb), alone on the -y side -->
  <joint name="f1_proximal" type="revolute">
    <parent link="palm"/><child link="f1_prox"/>
    <origin xyz="0.00279 -0.03126 0.04" rpy="1.5707963 -0.649262 -1.359611"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="1.51" effort="2" velocity="2"/>
  </joint>
  <link name="f1_prox">
    <inertial><origin xyz="0.021 -0.007 0"/><mass value="0.01"/><inertia ixx="6.73e-07" iyy="2.66e-06" izz="2.52e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.021 -0.007 0"/><geometry><box size="0.052 0.018 0.022"/></geometry></visual>
    <collision><origin xyz="0.021 -0.007 0"/><geometry><box size="0.052 0.018 0.022"/></geometry></collision>
  </link>
  <joint name="f1_distal" type="revolute">
    <parent link="f1_prox"/><child link="f1_dist"/>
    <origin xyz="0.044 -0.003 0"/><axis xyz="0 0 1"/><limit lower="0" upper="2.0" effort="2" velocity="2"/>
  </joint>
  <link name="f1_dist">
    <inertial><origin xyz="0.019 -0.005 0"/><mass value="0.01"/><inertia ixx="4.53e-07" iyy="2.42e-06" izz="2.2e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.019 -0.005 0"/><geometry><box size="0.05 0.012 0.02"/></geometry></visual>
    <collision><origin xyz="0.019 -0.005 0"/><geometry><box size="0.05 0.012 0.02"/></geometry></collision>
  </link>

  <!-- finger 2, +y side, +x -->
  <joint name="f2_proximal" type="revolute">
    <parent link="palm"/><child link="f2_prox"/>
    <origin xyz="0.02226 0.02707 0.04" rpy="1.5707963 -0.649262 1.38614"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="1.51" effort="2" velocity="2"/>
  </joint>
  <link name="f2_prox">
    <inertial><origin xyz="0.021 -0.007 0"/><mass value="0.01"/><inertia ixx="6.73e-07" iyy="2.66e-06" izz="2.52e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.021 -0.007 0"/><geometry><box size="0.052 0.018 0.022"/></geometry></visual>
    <collision><origin xyz="0.021 -0.007 0"/><geometry><box size="0.052 0.018 0.022"/></geometry></collision>
  </link>
  <joint name="f2_distal" type="revolute">
    <parent link="f2_prox"/><child link="f2_dist"/>
    <origin xyz="0.044 -0.003 0"/><axis xyz="0 0 1"/><limit lower="0" upper="2.0" effort="2" velocity="2"/>
  </joint>
  <link name="f2_dist">
    <inertial><origin xyz="0.019 -0.005 0"/><mass value="0.01"/><inertia ixx="4.53e-07" iyy="2.42e-06" izz="2.2e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.019 -0.005 0"/><geometry><box size="0.05 0.012 0.02"/></geometry></visual>
    <collision><origin xyz="0.019 -0.005 0"/><geometry><box size="0.05 0.012 0.02"/></geometry></collision>
  </link>

  <!-- finger 3, +y side, -x -->
  <joint name="f3_proximal" type="revolute">
    <parent link="palm"/><child link="f3_prox"/>
    <origin xyz="-0.02226 0.02707 0.04" rpy="1.5707963 -0.649262 1.755452"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="1.51" effort="2" velocity="2"/>
  </joint>
  <link name="f3_prox">
    <inertial><origin xyz="0.021 -0.007 0"/><mass value="0.01"/><inertia ixx="6.73e-07" iyy="2.66e-06" izz="2.52e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.021 -0.007 0"/><geometry><box size="0.052 0.018 0.022"/></geometry></visual>
    <collision><origin xyz="0.021 -0.007 0"/><geometry><box size="0.052 0.018 0.022"/></geometry></collision>
  </link>
  <joint name="f3_distal" type="revolute">
    <parent link="f3_prox"/><child link="f3_dist"/>
    <origin xyz="0.044 -0.003 0"/><axis xyz="0 0 1"/><limit lower="0" upper="2.0" effort="2" velocity="2"/>
  </joint>
  <link name="f3_dist">
    <inertial><origin xyz="0.019 -0.005 0"/><mass value="0.01"/><inertia ixx="4.53e-07" iyy="2.42e-06" izz="2.2e-06" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.019 -0.005 0"/><geometry><box size="0.05 0.012 0.02"/></geometry></visual>
    <collision><origin xyz="0.019 -0.005 0"/><geometry><box size="0.05 0.012 0.02"/></geometry></collision>
  </link>
</robot>
