# Three-jaw centric gripper authored for the egbench example plugin (see README.md).
name: tri_jaw
description: tri_jaw.urdf
source: authored (box geometry, egbench-example-plugin)
palm:
  link: palm
  xyz: [0.0, 0.0, 0.03]   # centre of the palm's top face
  approach: [0.0, 0.0, 1.0]
fingers:   # inner pad faces, 1.5 cm below the finger tips; each finger frame's x points radially outward
  - {name: f1, link: f1_finger, tip: [-0.006, 0.0, 0.055], pad_normal: [-1.0, 0.0, 0.0]}
  - {name: f2, link: f2_finger, tip: [-0.006, 0.0, 0.055], pad_normal: [-1.0, 0.0, 0.0]}
  - {name: f3, link: f3_finger, tip: [-0.006, 0.0, 0.055], pad_normal: [-1.0, 0.0, 0.0]}
actuators:
  - {name: close, joint: f1_slide, range: [0.0, 0.045], open: 0.0, squeeze: 0.01, max_force: 15.0, kp: 1500.0}
couplings:   # joint = a * actuator + b: one actuator moves all three jaws
  - {joint: f2_slide, actuator: close, a: 1.0}
  - {joint: f3_slide, actuator: close, a: 1.0}
closed_loops: []
friction: 1.0
