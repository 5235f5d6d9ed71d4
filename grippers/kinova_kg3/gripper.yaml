# Kinova KG-3 (Jaco2 3-finger hand), simplified: authored from published kinematics, box geometry (see README.md).
name: kinova_kg3
description: kinova_kg3.urdf
source: authored (Kinova j2n6s300 hand kinematics, box geometry)
palm:
  link: palm
  xyz: [0.0, 0.0, 0.04]   # centre of the palm's top face, on the hand axis
  approach: [0.0, 0.0, 1.0]
fingers:   # fingertip contact point: inner pad face of the distal phalanx, 1 cm from its tip
  - {name: f1, link: f1_dist, tip: [0.034, 0.001, 0.0], pad_normal: [0.0, 1.0, 0.0]}
  - {name: f2, link: f2_dist, tip: [0.034, 0.001, 0.0], pad_normal: [0.0, 1.0, 0.0]}
  - {name: f3, link: f3_dist, tip: [0.034, 0.001, 0.0], pad_normal: [0.0, 1.0, 0.0]}
actuators:
  - {name: f1, joint: f1_proximal, range: [0.0, 1.51], open: 0.0, squeeze: 0.3, max_force: 2.0, kp: 10.0, approach_margin: 0.5}
  - {name: f2, joint: f2_proximal, range: [0.0, 1.51], open: 0.0, squeeze: 0.3, max_force: 2.0, kp: 10.0, approach_margin: 0.5}
  - {name: f3, joint: f3_proximal, range: [0.0, 1.51], open: 0.0, squeeze: 0.3, max_force: 2.0, kp: 10.0, approach_margin: 0.5}
couplings:   # joint = a * actuator + b: the passive distal phalanx follows its finger's motor
  - {joint: f1_distal, actuator: f1, a: 0.5}
  - {joint: f2_distal, actuator: f2, a: 0.5}
  - {joint: f3_distal, actuator: f3, a: 0.5}
closed_loops: []
friction: 1.0
