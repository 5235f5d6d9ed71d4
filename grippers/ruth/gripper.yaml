# RUTH gripper (five-bar closed-loop palm, tendon-driven fingers), authored for egbench; see README.md.
name: ruth
description: ruth.urdf
source: authored (DESIGN §2 dimensions, box geometry)
palm:
  link: base
  xyz: [0.0, 0.03, 0.0]   # inside the five-bar, on the palm plane
  approach: [0.0, 0.0, 1.0]
fingers:   # inner face of the distal phalanx, 5 mm below its end
  - {name: f1, link: f1_phal2, tip: [0.006, 0.0, 0.03], pad_normal: [1.0, 0.0, 0.0]}
  - {name: f2, link: f2_phal2, tip: [0.006, 0.0, 0.03], pad_normal: [1.0, 0.0, 0.0]}
  - {name: f3, link: f3_phal2, tip: [-0.006, 0.0, 0.03], pad_normal: [-1.0, 0.0, 0.0]}
actuators:
  - {name: m1, joint: m1, range: [-1.0, 1.5707963], open: 0.6, max_force: 2.0, kp: 20.0, preshape: true}
  - {name: m2, joint: m2, range: [-1.5707963, 1.0], open: -0.6, max_force: 2.0, kp: 20.0, preshape: true}
  - {name: tendon, joint: f1_prox, range: [-0.3, 0.8], open: -0.3, squeeze: 0.2, max_force: 1.5, kp: 5.0, approach_margin: 0.4}
couplings:   # one tendon bends all three fingers; each distal joint turns twice as far as its proximal one
  - {joint: f2_prox, actuator: tendon, a: 1.0}
  - {joint: f3_prox, actuator: tendon, a: 1.0}
  - {joint: f1_dist, actuator: tendon, a: 2.0}
  - {joint: f2_dist, actuator: tendon, a: 2.0}
  - {joint: f3_dist, actuator: tendon, a: 2.0}
closed_loops:   # where the two distal links meet
  - {link_a: dist1, point_a: [0.070, 0.0, 0.0], link_b: dist2, point_b: [0.070, 0.0, 0.0]}
friction: 1.0
