# Kinova KG-3 (Jaco2 j2n6s300 hand), the real third-party model (kinova-ros via AdaGrasp, in
# ../shared/assets/grippers/kinova_kg3, see its SOURCE.md), mapped onto egbench roles so that its fingertip workspace
# can be compared with the authored kinova_kg3 (tests/test_real_grippers.py). Only link and joint names and our role
# mapping live here: the test substitutes ${SHARED} with the shared assets folder.
name: kinova_kg3_j2s300
description: "${SHARED}/grippers/kinova_kg3/kinova_kg3_j2s300_hand.urdf"
source: third-party (../shared/assets/grippers/kinova_kg3)
palm:
  link: j2n6s300_link_6
  # The hand has no flat palm face: the knuckle housings around the finger joints end at z = -0.115 .. -0.120, the
  # centre between them is a recess (-0.1025 on the axis). As in ours, the palm face is the finger-joint plane
  # (z = -0.11467 for finger 1, -0.11482 for fingers 2 and 3: their mean), on the hand axis.
  xyz: [0.0, 0.0, -0.11477]
  rpy: [3.1415927, 0.0, 0.0]   # the hand points along -z: half a turn about x, palm (x, y, z) = model (x, -y, -z)
  approach: [0.0, 0.0, 1.0]
fingers:   # inner pad face of the distal phalanx, 1 cm from its tip; pad normal +y, the side it closes towards
  - {name: f1, link: j2n6s300_link_finger_tip_1, tip: [0.0337, -0.0006, 0.0], pad_normal: [0.0, 1.0, 0.0]}
  - {name: f2, link: j2n6s300_link_finger_tip_2, tip: [0.0337, -0.0006, 0.0], pad_normal: [0.0, 1.0, 0.0]}
  - {name: f3, link: j2n6s300_link_finger_tip_3, tip: [0.0337, -0.0006, 0.0], pad_normal: [0.0, 1.0, 0.0]}
actuators:   # ours (f1, f2, f3) with ours' ranges, which are the URDF limits
  - {name: f1, joint: j2n6s300_joint_finger_1, range: [0.0, 1.51], open: 0.0}
  - {name: f2, joint: j2n6s300_joint_finger_2, range: [0.0, 1.51], open: 0.0}
  - {name: f3, joint: j2n6s300_joint_finger_3, range: [0.0, 1.51], open: 0.0}
couplings:   # the model has no <mimic> (the real distal phalanx is passive): ours' coupling, distal = 0.5 * proximal
  - {joint: j2n6s300_joint_finger_tip_1, actuator: f1, a: 0.5}
  - {joint: j2n6s300_joint_finger_tip_2, actuator: f2, a: 0.5}
  - {joint: j2n6s300_joint_finger_tip_3, actuator: f3, a: 0.5}
