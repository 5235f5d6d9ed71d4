# The dataset for the data-size curve of issue 12: 6× the small spec's training views for the five grippers that
# get positives (four_finger gets none at 4096 candidates, docs/dataset.md, and is the slowest to label). Train: 60
# primitives + 100 random pybullet_data objects × 3 views; test: the 20 YCB objects × 2 views. 2600 views.
# Measured: 3290 s with --workers 2 on 2 cores shared with other jobs (load average 3–8), 9364 positives
# (docs/efficientgrasp.md, "The medium dataset and the data-size curve"). Interrupt and rerun the same command to
# resume. Curve: train on 25/50/100 % of the training objects (`egbench train pssn --fraction F`).
name: medium
seed: 0
simulator: mujoco
protocol: efficientgrasp-v2  # labels accepted by the IK's rule and executed as v2 (issue 11), as the small spec
grippers: [barrett_bh8_280, parallel_jaw, ruth, kinova_kg3, robotiq_3f]
splits:
  train:
    object_sets:
      - {name: primitives, options: {count: 60}}
      - {name: pybullet_data, include: ["random_urdfs/*"], count: 100, pick: random}
    views: 3
  test:
    object_sets:
      - {name: ycb, options: {root: ../../../shared/assets/ycb}}
    views: 2
labels:
  contacts_on: complete
  candidates: 4096
  max_checked: 64
  audit: 16
workers: 2
