# Parallel-jaw gripper authored for egbench (see README.md).
name: parallel_jaw
description: parallel_jaw.urdf
source: authored (box geometry)
palm:
  link: palm
  xyz: [0.0, 0.0, 0.03]   # centre of the palm's top face
  approach: [0.0, 0.0, 1.0]
fingers:   # inner pad faces, 1.5 cm below the finger tips
  - {name: left, link: left_finger, tip: [0.0, -0.005, 0.045], pad_normal: [0.0, -1.0, 0.0]}
  - {name: right, link: right_finger, tip: [0.0, 0.005, 0.045], pad_normal: [0.0, 1.0, 0.0]}
actuators:
  - {name: close, joint: left_slide, range: [0.0, 0.045], open: 0.0, squeeze: 0.01, max_force: 15.0, kp: 1500.0}
couplings:
  - {joint: right_slide, actuator: close, a: 1.0}
closed_loops: []
friction: 1.0
