# Allegro-like four-finger hand (index, middle, ring + an opposing thumb), authored for egbench from published
# Allegro dimensions (see README.md).
name: four_finger
description: four_finger.urdf
source: authored (Allegro-like dimensions, box geometry)
palm:
  link: palm
  xyz: [0.0, 0.0, 0.03]   # centre of the palm's top face
  approach: [0.0, 0.0, 1.0]
fingers:   # fingertip contact point: inner pad face of the distal link, 2.7 cm from its joint
  - {name: index, link: index_dist, tip: [-0.0098, 0.0, 0.027], pad_normal: [-1.0, 0.0, 0.0]}
  - {name: middle, link: middle_dist, tip: [-0.0098, 0.0, 0.027], pad_normal: [-1.0, 0.0, 0.0]}
  - {name: ring, link: ring_dist, tip: [-0.0098, 0.0, 0.027], pad_normal: [-1.0, 0.0, 0.0]}
  - {name: thumb, link: thumb_dist, tip: [-0.0098, 0.0, 0.027], pad_normal: [-1.0, 0.0, 0.0]}
# workspace_range: the grasp workspace samples flexion up to 0.3 rad (the best of 0.25..1.61 measured): with equal
# flexion the middle finger and the thumb meet just below 0.2 rad, then pass each other, pads facing away (README.md).
actuators:
  - {name: spread, joint: index_abd, range: [-0.47, 0.47], open: 0.0, squeeze: 0.0, max_force: 5.0, kp: 30.0, preshape: true}
  - {name: opposition, joint: thumb_opp, range: [-0.57, 0.57], open: 0.0, squeeze: 0.0, max_force: 5.0, kp: 30.0, preshape: true}
  - {name: index, joint: index_j1, range: [-0.196, 1.61], workspace_range: [-0.196, 0.3], open: -0.196, squeeze: 0.3, max_force: 3.0, kp: 10.0, approach_margin: 0.5}
  - {name: middle, joint: middle_j1, range: [-0.196, 1.61], workspace_range: [-0.196, 0.3], open: -0.196, squeeze: 0.3, max_force: 3.0, kp: 10.0, approach_margin: 0.5}
  - {name: ring, joint: ring_j1, range: [-0.196, 1.61], workspace_range: [-0.196, 0.3], open: -0.196, squeeze: 0.3, max_force: 3.0, kp: 10.0, approach_margin: 0.5}
  - {name: thumb, joint: thumb_j1, range: [-0.196, 1.61], workspace_range: [-0.196, 0.3], open: -0.196, squeeze: 0.3, max_force: 3.0, kp: 10.0, approach_margin: 0.5}
couplings:   # joint = a * actuator + b
  - {joint: ring_abd, actuator: spread, a: 1.0}
  - {joint: index_j2, actuator: index, a: 0.6}
  - {joint: index_j3, actuator: index, a: 0.4}
  - {joint: middle_j2, actuator: middle, a: 0.6}
  - {joint: middle_j3, actuator: middle, a: 0.4}
  - {joint: ring_j2, actuator: ring, a: 0.6}
  - {joint: ring_j3, actuator: ring, a: 0.4}
  - {joint: thumb_j2, actuator: thumb, a: 0.6}
  - {joint: thumb_j3, actuator: thumb, a: 0.4}
closed_loops: []
friction: 1.0
planning:
  palm_point: tip_plane   # the thumb opposes a row of three: the fingertips lie in no plane across the approach
