<?xml version="1.0"?>
<!-- UR5, authored for egbench from its published DH parameters (DESIGN §2): d1 = 0.089159, a2 = -0.425,
     a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823; alpha = (pi/2, 0, 0, pi/2, -pi/2, 0). Each joint
     origin is the previous DH frame's constant part Tz(d) Tx(a) Rx(alpha). Simple geometry (boxes). -->
<robot name="ur5">
  <link name="ur5_base">
    <inertial><mass value="4.0"/><inertia ixx="0.0061" iyy="0.0061" izz="0.0056" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.15 0.15 0.06"/></geometry></collision>
  </link>
  <joint name="shoulder_pan" type="revolute">
    <parent link="ur5_base"/><child link="ur5_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
  </joint>
  <link name="ur5_shoulder">
    <inertial><origin xyz="0 0 0.07"/><mass value="3.7"/><inertia ixx="0.0102" iyy="0.0102" izz="0.0067" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.075"/><geometry><box size="0.12 0.12 0.09"/></geometry></collision>
  </link>
  <joint name="shoulder_lift" type="revolute">
    <parent link="ur5_shoulder"/><child link="ur5_upper_arm"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="0" effort="150" velocity="3.15"/>
  </joint>
  <link name="ur5_upper_arm">
    <inertial><origin xyz="-0.2125 0 0.136"/><mass value="8.4"/><inertia ixx="0.0151" iyy="0.134" izz="0.134" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="-0.2125 0 0.136"/><geometry><box size="0.50 0.10 0.10"/></geometry></collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="ur5_upper_arm"/><child link="ur5_forearm"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/>
  </joint>
  <link name="ur5_forearm">
    <inertial><origin xyz="-0.196 0 0.017"/><mass value="2.33"/><inertia ixx="0.0041" iyy="0.0311" izz="0.0311" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="-0.196 0 0.017"/><geometry><box size="0.44 0.075 0.075"/></geometry></collision>
  </link>
  <joint name="wrist_1" type="revolute">
    <parent link="ur5_forearm"/><child link="ur5_wrist_1"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="ur5_wrist_1">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.22"/><inertia ixx="0.0012" iyy="0.0012" izz="0.0012" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.07 0.07 0.07"/></geometry></collision>
  </link>
  <joint name="wrist_2" type="revolute">
    <parent link="ur5_wrist_1"/><child link="ur5_wrist_2"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="ur5_wrist_2">
    <inertial><origin xyz="0 0 0.09"/><mass value="1.22"/><inertia ixx="0.0012" iyy="0.0012" izz="0.0012" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.06"/><geometry><box size="0.07 0.07 0.07"/></geometry></collision>
  </link>
  <joint name="wrist_3" type="revolute">
    <parent link="ur5_wrist_2"/><child link="ur5_wrist_3"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="ur5_wrist_3">
    <inertial><origin xyz="0 0 0.06"/><mass value="0.19"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.06"/><geometry><box size="0.07 0.07 0.03"/></geometry></collision>
  </link>
  <joint name="flange_fixed" type="fixed">
    <parent link="ur5_wrist_3"/><child link="ur5_flange"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
  <link name="ur5_flange">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
