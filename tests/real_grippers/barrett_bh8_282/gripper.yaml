# BarrettHand BH8-282, the real third-party model (Robotnik barrett_hand_description via AdaGrasp, in
# ../shared/assets/grippers/barrett_bh8_282, see its SOURCE.md), mapped onto egbench roles so that its fingertip
# workspace can be compared with the authored barrett_bh8_280 (tests/test_real_grippers.py). Only link and joint names
# and our role mapping live here: the test substitutes ${SHARED} with the shared assets folder.
name: barrett_bh8_282
description: "${SHARED}/grippers/barrett_bh8_282/barrett_bh8_282.urdf"
source: third-party (../shared/assets/grippers/barrett_bh8_282)
palm:
  link: bh_base_link
  xyz: [0.0, 0.0, 0.06]        # centre of the palm's flat top face (the palm mesh on the hand axis)
  approach: [0.0, 0.0, 1.0]
fingers:   # inner pad face of the distal link (bent 39 deg inwards), 1 cm from its tip; pad normal across it, inwards
  - {name: f1, link: bh_finger_13_link, tip: [-0.0317, 0.0389, 0.0], pad_normal: [0.624, 0.781, 0.0]}
  - {name: f2, link: bh_finger_23_link, tip: [-0.0317, 0.0389, 0.0], pad_normal: [0.624, 0.781, 0.0]}
  - {name: f3, link: bh_finger_33_link, tip: [-0.0317, 0.0389, 0.0], pad_normal: [0.624, 0.781, 0.0]}
actuators:   # ours (spread, f1, f2, f3), ranges clipped to the URDF limits (flexion 2.443 -> 2.44)
  - {name: spread, joint: bh_j11_joint, range: [0.0, 3.1415927], open: 0.0, preshape: true}
  - {name: f1, joint: bh_j12_joint, range: [0.0, 2.44], open: 0.0}
  - {name: f2, joint: bh_j22_joint, range: [0.0, 2.44], open: 0.0}
  - {name: f3, joint: bh_j32_joint, range: [0.0, 2.44], open: 0.0}
couplings:   # the URDF's four <mimic> joints (egbench's parser ignores <mimic>, so they are spelled out here)
  - {joint: bh_j21_joint, actuator: spread, a: 1.0}
  - {joint: bh_j13_joint, actuator: f1, a: 0.344262295082}
  - {joint: bh_j23_joint, actuator: f2, a: 0.344262295082}
  - {joint: bh_j33_joint, actuator: f3, a: 0.344262295082}
