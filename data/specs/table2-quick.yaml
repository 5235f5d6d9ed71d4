# Table II, quick (docs/reproduction/index.md): the test split of small.yaml (20 YCB objects × 1 view) for the three
# grippers of the paper's Table II only, so that `egbench eval pssn` can score the shipped models without the
# training views. Same seed, simulator, protocol and label settings as small.yaml: the same views and labels.
name: table2-quick
seed: 0
simulator: mujoco
protocol: efficientgrasp-v2
grippers: [robotiq_3f, kinova_kg3, barrett_bh8_280]
splits:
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
