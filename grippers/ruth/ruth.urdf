<?xml version="1.0"?>
<!-- RUTH gripper, authored for egbench from the published dimensions (DESIGN §2): a planar five-bar palm
     (ground 0.070, proximal links 0.0285, distal links 0.070) with three tendon-driven fingers. The URDF holds
     the five-bar as two open chains (base-prox1-dist1, base-prox2-dist2); gripper.yaml closes the loop where the
     distal links meet. Zero pose: proximal links along the ground line, pointing at each other (loop closed).
     Boxes only. Units: metres, radians, kilograms. -->
<robot name="ruth">
  <link name="base">
    <inertial><origin xyz="0 0.035 -0.006"/><mass value="0.3"/><inertia ixx="4e-4" iyy="4e-4" izz="7e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.035 -0.006"/><geometry><box size="0.11 0.13 0.012"/></geometry></visual>
    <collision><origin xyz="0 0.035 -0.006"/><geometry><box size="0.11 0.13 0.012"/></geometry></collision>
  </link>

  <!-- chain 1: motor m1 at A1 = (-0.035, 0), proximal link along +x at zero -->
  <joint name="m1" type="revolute">
    <parent link="base"/><child link="prox1"/>
    <origin xyz="-0.035 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1.0" upper="1.5707963" effort="2" velocity="3"/>
  </joint>
  <link name="prox1">
    <inertial><origin xyz="0.01425 0 0.003"/><mass value="0.01"/><inertia ixx="1e-6" iyy="2e-6" izz="2e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.01425 0 0.003"/><geometry><box size="0.0285 0.008 0.006"/></geometry></visual>
    <collision><origin xyz="0.01425 0 0.003"/><geometry><box size="0.0285 0.008 0.006"/></geometry></collision>
  </link>
  <joint name="d1" type="continuous">
    <parent link="prox1"/><child link="dist1"/>
    <origin xyz="0.0285 0 0" rpy="0 0 1.4778052"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="dist1">
    <inertial><origin xyz="0.035 0 0.009"/><mass value="0.02"/><inertia ixx="1e-6" iyy="9e-6" izz="9e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.035 0 0.009"/><geometry><box size="0.070 0.008 0.006"/></geometry></visual>
    <collision><origin xyz="0.035 0 0.009"/><geometry><box size="0.070 0.008 0.006"/></geometry></collision>
  </link>

  <!-- chain 2: motor m2 at A2 = (+0.035, 0), proximal link along -x at zero -->
  <joint name="m2" type="revolute">
    <parent link="base"/><child link="prox2"/>
    <origin xyz="0.035 0 0" rpy="0 0 3.1415927"/>
    <axis xyz="0 0 1"/><limit lower="-1.5707963" upper="1.0" effort="2" velocity="3"/>
  </joint>
  <link name="prox2">
    <inertial><origin xyz="0.01425 0 0.003"/><mass value="0.01"/><inertia ixx="1e-6" iyy="2e-6" izz="2e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.01425 0 0.003"/><geometry><box size="0.0285 0.008 0.006"/></geometry></visual>
    <collision><origin xyz="0.01425 0 0.003"/><geometry><box size="0.0285 0.008 0.006"/></geometry></collision>
  </link>
  <joint name="d2" type="continuous">
    <parent link="prox2"/><child link="dist2"/>
    <origin xyz="0.0285 0 0" rpy="0 0 -1.4778052"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="dist2">
    <inertial><origin xyz="0.035 0 0.003"/><mass value="0.02"/><inertia ixx="1e-6" iyy="9e-6" izz="9e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.035 0 0.003"/><geometry><box size="0.070 0.008 0.006"/></geometry></visual>
    <collision><origin xyz="0.035 0 0.003"/><geometry><box size="0.070 0.008 0.006"/></geometry></collision>
  </link>

  <!-- finger 1: on dist1 at its proximal joint, bending along +x of dist1 (towards the meeting point) -->
  <joint name="f1_base" type="fixed">
    <parent link="dist1"/><child link="f1_mount"/>
    <origin xyz="0 0 0.01085"/>
  </joint>
  <link name="f1_mount">
    <inertial><origin xyz="0 0 0"/><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="f1_prox" type="revolute">
    <parent link="f1_mount"/><child link="f1_phal1"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-0.6" upper="1.2" effort="2" velocity="3"/>
  </joint>
  <link name="f1_phal1">
    <inertial><origin xyz="0 0 0.022"/><mass value="0.01"/><inertia ixx="2e-6" iyy="2e-6" izz="5e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02235"/><geometry><box size="0.012 0.016 0.0447"/></geometry></visual>
    <collision><origin xyz="0 0 0.02235"/><geometry><box size="0.012 0.016 0.0447"/></geometry></collision>
  </link>
  <joint name="f1_dist" type="revolute">
    <parent link="f1_phal1"/><child link="f1_phal2"/>
    <origin xyz="0 0 0.0447"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="2.4" effort="2" velocity="6"/>
  </joint>
  <link name="f1_phal2">
    <inertial><origin xyz="0 0 0.0175"/><mass value="0.008"/><inertia ixx="1e-6" iyy="1e-6" izz="3e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0175"/><geometry><box size="0.012 0.016 0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><box size="0.012 0.016 0.035"/></geometry></collision>
  </link>

  <!-- finger 2: on dist2 at its proximal joint, bending along +x of dist2 -->
  <joint name="f2_base" type="fixed">
    <parent link="dist2"/><child link="f2_mount"/>
    <origin xyz="0 0 0.01085"/>
  </joint>
  <link name="f2_mount">
    <inertial><origin xyz="0 0 0"/><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="f2_prox" type="revolute">
    <parent link="f2_mount"/><child link="f2_phal1"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-0.6" upper="1.2" effort="2" velocity="3"/>
  </joint>
  <link name="f2_phal1">
    <inertial><origin xyz="0 0 0.022"/><mass value="0.01"/><inertia ixx="2e-6" iyy="2e-6" izz="5e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02235"/><geometry><box size="0.012 0.016 0.0447"/></geometry></visual>
    <collision><origin xyz="0 0 0.02235"/><geometry><box size="0.012 0.016 0.0447"/></geometry></collision>
  </link>
  <joint name="f2_dist" type="revolute">
    <parent link="f2_phal1"/><child link="f2_phal2"/>
    <origin xyz="0 0 0.0447"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="2.4" effort="2" velocity="6"/>
  </joint>
  <link name="f2_phal2">
    <inertial><origin xyz="0 0 0.0175"/><mass value="0.008"/><inertia ixx="1e-6" iyy="1e-6" izz="3e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0175"/><geometry><box size="0.012 0.016 0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><box size="0.012 0.016 0.035"/></geometry></collision>
  </link>

  <!-- finger 3: at the far end of dist1 (where the loop closes), bending along -x of dist1 -->
  <joint name="f3_base" type="fixed">
    <parent link="dist1"/><child link="f3_mount"/>
    <origin xyz="0.070 0 0.01085"/>
  </joint>
  <link name="f3_mount">
    <inertial><origin xyz="0 0 0"/><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="f3_prox" type="revolute">
    <parent link="f3_mount"/><child link="f3_phal1"/>
    <origin xyz="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.6" upper="1.2" effort="2" velocity="3"/>
  </joint>
  <link name="f3_phal1">
    <inertial><origin xyz="0 0 0.022"/><mass value="0.01"/><inertia ixx="2e-6" iyy="2e-6" izz="5e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02235"/><geometry><box size="0.012 0.016 0.0447"/></geometry></visual>
    <collision><origin xyz="0 0 0.02235"/><geometry><box size="0.012 0.016 0.0447"/></geometry></collision>
  </link>
  <joint name="f3_dist" type="revolute">
    <parent link="f3_phal1"/><child link="f3_phal2"/>
    <origin xyz="0 0 0.0447"/><axis xyz="0 -1 0"/><limit lower="-1.2" upper="2.4" effort="2" velocity="6"/>
  </joint>
  <link name="f3_phal2">
    <inertial><origin xyz="0 0 0.0175"/><mass value="0.008"/><inertia ixx="1e-6" iyy="1e-6" izz="3e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0175"/><geometry><box size="0.012 0.016 0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><box size="0.012 0.016 0.035"/></geometry></collision>
  </link>
</robot>
