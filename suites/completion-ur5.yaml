# completion.yaml on the UR5 (the paper's arm), MuJoCo only: 4 generator configurations × 4 grippers × 20 YCB
# objects = 320 trials. Measured: docs/efficientgrasp.md ("The unseen side").
name: completion-ur5
seed: 0
simulators: [mujoco]
grippers:
  - {name: robotiq_3f, arm: ur5}
  - {name: barrett_bh8_280, arm: ur5}
  - {name: kinova_kg3, arm: ur5}
  - {name: ruth, arm: ur5}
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
output: ../runs/completion-ur5
workers: 2
overrides: {solve_timeout_s: 900, propose_timeout_s: 900, trial_timeout_s: 3600}
