# The unseen side (issue 12): each generator with and without `complete: mirror` (the observed cloud plus its
# reflection through the object's estimated vertical axis), on the 20 shared YCB objects, the four 3-finger grippers,
# floating, on every engine, one trial per object, the same trial seeds for every generator (completion-ur5.yaml: the
# same on the UR5 in MuJoCo). `efficientgrasp` completes by default; `random` does not unless told.
# 4 generator configurations × 3 engines × 4 grippers × 20 objects = 960 trials. Measured: docs/efficientgrasp.md
# ("The unseen side").
name: completion
seed: 0
simulators: [mujoco, pybullet, sapien]
grippers:
  - robotiq_3f
  - barrett_bh8_280
  - kinova_kg3
  - ruth
generators:
  - random
  - {name: random, options: {complete: mirror}}
  - {name: efficientgrasp, options: {complete: none}}
  - efficientgrasp
ik_solvers: [analytic]
object_sets:
  - {name: ycb, options: {root: ../../shared/assets/ycb}}
trials_per_object: 1
protocol: efficientgrasp-v2
output: ../runs/completion
workers: 2
overrides: {solve_timeout_s: 900, propose_timeout_s: 900, trial_timeout_s: 3600}
