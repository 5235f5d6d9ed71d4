# UR5 authored from its DH parameters (see README.md). The base sits on the table, behind the objects.
name: ur5
description: ur5.urdf
flange: ur5_flange
base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}   # in the world; objects are placed around (0.5, 0)
mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}   # the gripper's root link in the flange frame
home: [1.5707963, -1.9, 1.9, -1.5707963, -1.5707963, 0.0]   # over +y, tool down: out of the camera view
kp: 3000.0
max_force: 300.0
position_tolerance: 0.002     # m: an arm pose this far from the wrist target is unreachable
orientation_tolerance: 0.02   # rad
ik_seeds:   # other starting points for the IK: tool down over the table, elbow up, both shoulder turns
  - [0.0, -1.9, 1.9, -1.5707963, -1.5707963, 0.0]
  - [0.0, -1.2, 1.2, -1.5707963, -1.5707963, 0.0]
  - [-1.5707963, -1.9, 1.9, -1.5707963, -1.5707963, 0.0]
