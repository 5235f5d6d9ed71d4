# BarrettHand BH8-280 (simplified, authored from published kinematics; see README.md).
name: barrett_bh8_280
description: barrett_bh8_280.urdf
source: authored (DESIGN §2 kinematics, box geometry)
palm:
  link: palm
  xyz: [0.0, 0.0, 0.06]   # centre of the palm's top face, 1 mm above the flexion axes
  approach: [0.0, 0.0, 1.0]
fingers:   # fingertip contact point: inner pad face of the (bent) distal link, 1 cm from the tip
  - {name: f1, link: f1_dist, tip: [0.049, 0.0, 0.01], pad_normal: [0.0, 0.0, 1.0]}
  - {name: f2, link: f2_dist, tip: [0.049, 0.0, 0.01], pad_normal: [0.0, 0.0, 1.0]}
  - {name: f3, link: f3_dist, tip: [0.049, 0.0, 0.01], pad_normal: [0.0, 0.0, 1.0]}
actuators:
  - {name: spread, joint: f1_spread, range: [0.0, 3.1415927], open: 0.0, squeeze: 0.0, max_force: 5.0, kp: 30.0, preshape: true}
  - {name: f1, joint: f1_medial, range: [0.0, 2.443], open: 0.3, squeeze: 0.25, max_force: 3.0, kp: 20.0, approach_margin: 0.6}
  - {name: f2, joint: f2_medial, range: [0.0, 2.443], open: 0.3, squeeze: 0.25, max_force: 3.0, kp: 20.0, approach_margin: 0.6}
  - {name: f3, joint: f3_medial, range: [0.0, 2.443], open: 0.3, squeeze: 0.25, max_force: 3.0, kp: 20.0, approach_margin: 0.6}
couplings:   # joint = a * actuator + b
  - {joint: f2_spread, actuator: spread, a: 1.0}
  - {joint: f1_distal, actuator: f1, a: 0.344262}
  - {joint: f2_distal, actuator: f2, a: 0.344262}
  - {joint: f3_distal, actuator: f3, a: 0.344262}
closed_loops: []
friction: 1.0
