# Robotiq 3-Finger Adaptive Gripper, the real third-party model (ROS-Industrial robotiq_3f via AdaGrasp, in
# ../shared/assets/grippers/robotiq_3f/urdf_adagrasp, see ../SOURCE.md), mapped onto egbench roles so that its fingertip
# workspace can be compared with the authored robotiq_3f (tests/test_real_grippers.py). Only link and joint names and
# our role mapping live here: the test substitutes ${SHARED} with the shared assets folder.
name: robotiq_3f_adagrasp
description: "${SHARED}/grippers/robotiq_3f/urdf_adagrasp/robotiq_3f.urdf"
source: third-party (../shared/assets/grippers/robotiq_3f/urdf_adagrasp)
palm:
  link: palm
  xyz: [0.0, 0.0508, 0.0]       # centre of the palm face (the palm mesh's flat face at y = 0.0508)
  rpy: [-1.5707963, 0.0, 0.0]   # the model's approach is +y: palm (x, y, z) = model (x, -z, y), fingers 1, 2 at x < 0
  approach: [0.0, 0.0, 1.0]
fingers:   # inner pad face of the distal link, 1 cm from its tip; pad normal across it, inwards
  - {name: f1, link: finger_1_link_3, tip: [0.0204, 0.0209, 0.0], pad_normal: [-0.497, 0.868, 0.0]}
  - {name: f2, link: finger_2_link_3, tip: [0.0204, 0.0209, 0.0], pad_normal: [-0.497, 0.868, 0.0]}
  - {name: f3, link: finger_middle_link_3, tip: [0.0204, 0.0209, 0.0], pad_normal: [-0.497, 0.868, 0.0]}
actuators:   # ours (scissor, f1, f2, f3) with ours' ranges, which lie within the URDF limits
  - {name: scissor, joint: palm_finger_1_joint, range: [-0.1784, 0.192], open: 0.0, preshape: true}
  - {name: f1, joint: finger_1_joint_1, range: [0.2, 1.2218], open: 0.2}
  - {name: f2, joint: finger_2_joint_1, range: [0.2, 1.2218], open: 0.2}
  - {name: f3, joint: finger_middle_joint_1, range: [0.2, 1.2218], open: 0.2}
couplings:   # the model has no <mimic>: ours' couplings (finger 2's scissor joint is finger 1's mirror image here)
  - {joint: palm_finger_2_joint, actuator: scissor, a: -1.0}
  - {joint: finger_1_joint_2, actuator: f1, a: 0.3}
  - {joint: finger_1_joint_3, actuator: f1, a: -0.9}
  - {joint: finger_2_joint_2, actuator: f2, a: 0.3}
  - {joint: finger_2_joint_3, actuator: f2, a: -0.9}
  - {joint: finger_middle_joint_2, actuator: f3, a: 0.3}
  - {joint: finger_middle_joint_3, actuator: f3, a: -0.9}
