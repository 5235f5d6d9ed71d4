# Robotiq 3-Finger Adaptive Gripper (simplified, authored from published kinematics; see README.md).
name: robotiq_3f
description: robotiq_3f.urdf
source: authored (ROS-Industrial robotiq_3f kinematics, box geometry)
palm:
  link: palm
  xyz: [0.0, 0.0, 0.0508]   # centre of the palm face
  approach: [0.0, 0.0, 1.0]
fingers:   # fingertip contact point: inner pad face of the distal phalanx, 1 cm from its end
  - {name: f1, link: f1_dist, tip: [-0.009, 0.0, 0.028], pad_normal: [-1.0, 0.0, 0.0]}
  - {name: f2, link: f2_dist, tip: [-0.009, 0.0, 0.028], pad_normal: [-1.0, 0.0, 0.0]}
  - {name: f3, link: f3_dist, tip: [-0.009, 0.0, 0.028], pad_normal: [-1.0, 0.0, 0.0]}
actuators:   # 4 motors, as on the real gripper: one scissor (fingers 1 and 2) + one per finger
  - {name: scissor, joint: f1_scissor, range: [-0.1784, 0.192], open: 0.0, squeeze: 0.0, max_force: 5.0, kp: 30.0, preshape: true}
  - {name: f1, joint: f1_j1, range: [0.2, 1.2218], open: 0.2, squeeze: 0.25, max_force: 5.0, kp: 20.0, approach_margin: 0.4}
  - {name: f2, joint: f2_j1, range: [0.2, 1.2218], open: 0.2, squeeze: 0.25, max_force: 5.0, kp: 20.0, approach_margin: 0.4}
  - {name: f3, joint: f3_j1, range: [0.2, 1.2218], open: 0.2, squeeze: 0.25, max_force: 5.0, kp: 20.0, approach_margin: 0.4}
couplings:   # joint = a * actuator + b; the under-actuated phalanges follow phalanx 1
  - {joint: f2_scissor, actuator: scissor, a: 1.0}
  - {joint: f1_j2, actuator: f1, a: 0.3}
  - {joint: f1_j3, actuator: f1, a: -0.9}
  - {joint: f2_j2, actuator: f2, a: 0.3}
  - {joint: f2_j3, actuator: f2, a: -0.9}
  - {joint: f3_j2, actuator: f3, a: 0.3}
  - {joint: f3_j3, actuator: f3, a: -0.9}
closed_loops: []
friction: 1.0
