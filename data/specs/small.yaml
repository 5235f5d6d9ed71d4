# The CPU dataset: every built-in gripper; train on primitives + pybullet_data random objects, test on YCB
# (../shared/assets/ycb beside the repository; the root below is relative to this file). Splits are by object.
# 432 views; 8.9 min with --workers 2 on 2 cores shared with other jobs (docs/dataset.md).
name: small
seed: 0
simulator: mujoco
protocol: efficientgrasp-v2  # labels accepted by the IK's rule and executed as v2 (issue 11)
grippers: [barrett_bh8_280, parallel_jaw, ruth, kinova_kg3, robotiq_3f, four_finger]
splits:
  train:
    object_sets:
      - name: primitives
      - {name: pybullet_data, include: ["random_urdfs/*"], count: 16, pick: random}
    views: 2
  test:
    object_sets:
      - {name: ycb, options: {root: ../../../shared/assets/ycb}}
    views: 1
labels:
  contacts_on: complete
  candidates: 4096
  max_checked: 64
  audit: 16
workers: 2
