# Allegro Hand (right), the real third-party model (SimLab allegro_hand_description via dex-urdf, in
# ../shared/assets/grippers/allegro_hand/urdf_dexurdf, see ../SOURCE.md), mapped onto egbench roles so that its
# fingertip workspace can be compared with the authored, Allegro-like four_finger (tests/test_real_grippers.py). Only
# link and joint names and our role mapping live here: the test substitutes ${SHARED} with the shared assets folder.
#
# The Allegro is anthropomorphic: its fingers stand on the top of the palm along +z and curl towards +x (the palm
# side), the thumb is mounted 4.6 cm lower, on the +y side. Ours puts all four digits on one palm face. Palm frame as
# ours: on the top face, where the finger bases sit, approach +z along which the fingers extend, the fingers curling
# towards palm -y. A right hand cannot be turned into ours' finger order (that would need a mirror): index and ring
# swap sides, which the pooled comparison does not see.
name: allegro_right
description: "${SHARED}/grippers/allegro_hand/urdf_dexurdf/allegro_hand_right.urdf"
source: third-party (../shared/assets/grippers/allegro_hand/urdf_dexurdf)
palm:
  link: base_link
  xyz: [-0.009, 0.0, 0.0]        # centre of the palm's top face (the finger-base plane, z = 0)
  rpy: [0.0, 0.0, 1.5707963]     # palm (x, y, z) = model (y, -x, z)
  approach: [0.0, 0.0, 1.0]
fingers:   # inner side of the hemispherical fingertip (radius 0.012) at its equator; pad normal +x, the curl side
  - {name: index, link: link_3.0_tip, tip: [0.012, 0.0, -0.012], pad_normal: [1.0, 0.0, 0.0]}
  - {name: middle, link: link_7.0_tip, tip: [0.012, 0.0, -0.012], pad_normal: [1.0, 0.0, 0.0]}
  - {name: ring, link: link_11.0_tip, tip: [0.012, 0.0, -0.012], pad_normal: [1.0, 0.0, 0.0]}
  - {name: thumb, link: link_15.0_tip, tip: [0.012, 0.0, -0.012], pad_normal: [1.0, 0.0, 0.0]}
actuators:   # ours (spread, opposition, index, middle, ring, thumb), ours' ranges clipped to the URDF limits
  # spread: on the ring's base joint (positive turns it towards the middle finger, as ours; the index is coupled).
  # Ours' [-0.47, 0.9] is clipped to the Allegro's +-0.47.
  - {name: spread, joint: joint_8.0, range: [-0.47, 0.47], open: 0.0, preshape: true}
  # opposition: ours turns the thumb about its own axis, aiming its curl; the Allegro's joint doing that is
  # joint_13.0, whose zero is not ours: its own range [-0.105, 1.163] (ours [-0.57, 0.57], 0.13 rad narrower).
  - {name: opposition, joint: joint_13.0, range: [-0.105, 1.163], open: 0.0, preshape: true}
  - {name: index, joint: joint_1.0, range: [-0.196, 1.61], open: -0.196}
  - {name: middle, joint: joint_5.0, range: [-0.196, 1.61], open: -0.196}
  - {name: ring, joint: joint_9.0, range: [-0.196, 1.61], open: -0.196}
  - {name: thumb, joint: joint_14.0, range: [-0.189, 1.61], open: -0.189}   # ours' -0.196 clipped to -0.189
couplings:   # the model has no <mimic>: ours' couplings; the middle finger's base joint joint_4.0 stays at zero
  - {joint: joint_0.0, actuator: spread, a: -1.0}   # the index mirrors the ring
  # Ours has no joint that swings the thumb from beside the index to in front of the palm: held there (its upper limit).
  - {joint: joint_12.0, actuator: opposition, a: 0.0, b: 1.396}
  - {joint: joint_2.0, actuator: index, a: 0.6}
  - {joint: joint_3.0, actuator: index, a: 0.4}
  - {joint: joint_6.0, actuator: middle, a: 0.6}
  - {joint: joint_7.0, actuator: middle, a: 0.4}
  - {joint: joint_10.0, actuator: ring, a: 0.6}
  - {joint: joint_11.0, actuator: ring, a: 0.4}
  - {joint: joint_15.0, actuator: thumb, a: 0.6}   # the Allegro thumb flexes in two joints (ours in three)
