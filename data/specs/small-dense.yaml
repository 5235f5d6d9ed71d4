# The small spec's views (the same seeds, clouds and objects) with denser labels, for the stage-2/3 study of issue 12:
# 16384 candidates a view (small: 4096) and up to 512 of the GQS- and signature-passing sets checked in full (small:
# 64), so that far more of a view's good pairs are labelled positive. Four grippers: RUTH's closed-loop IK makes its
# 512 checks take about a minute a view (72 views), four_finger gets few positives. 288 views, about 15 minutes on
# one core (docs/efficientgrasp.md, "Denser labels").
name: small-dense
seed: 0
simulator: mujoco
protocol: efficientgrasp-v2
grippers: [barrett_bh8_280, parallel_jaw, kinova_kg3, robotiq_3f]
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
  candidates: 16384
  max_checked: 512
  audit: 16
workers: 2
