# A larger dataset for machines with many cores (not run here): all 1000 random pybullet_data objects and the
# primitives for training, YCB for testing, 8 views per object, 4× the candidates of "small". 49,440 views, about
# 115× the small spec's and ~5× the ε work per view: on the order of 100-200 core-hours (docs/dataset.md).
name: paper
seed: 0
simulator: mujoco
protocol: efficientgrasp-v1
grippers: [barrett_bh8_280, parallel_jaw, ruth, kinova_kg3, robotiq_3f, four_finger]
splits:
  train:
    object_sets:
      - name: primitives
      - {name: pybullet_data, include: ["random_urdfs/*"]}
    views: 8
  test:
    object_sets:
      - {name: ycb, options: {root: ../../../shared/assets/ycb}}
    views: 8
labels:
  contacts_on: complete
  candidates: 16384
  max_checked: 512
  audit: 64
workers: 32
