# The quick variant of paper_table3.yaml: every cell of the full suite (3 backends × 3 grippers on the UR5 ×
# 3 generators × 2 IK solvers = 54) on 2 of its 16 YCB objects (the tomato soup can and the potted meat can) × 1
# pose: 108 trials. From a timed run's CPU time, about 5 minutes on 2 idle cores (docs/reproduction/index.md);
# more objects (include) fit in 20 minutes there. The report in docs/reproduction/ comes from exactly:
#   egbench run suites/paper_table3-quick.yaml --workers 2
#   egbench report runs/paper_table3-quick --out docs/reproduction --notes docs/reproduction/notes.md \
#     --training plugins/egbench_efficientgrasp/checkpoints --training plugins/egbench_unigrasp/checkpoints
name: paper_table3-quick
seed: 0
simulators: [pybullet, mujoco, sapien]
grippers:
  - {name: robotiq_3f, arm: ur5}
  - {name: barrett_bh8_280, arm: ur5}
  - {name: ruth, arm: ur5}
generators: [efficientgrasp, unigrasp, random]
ik_solvers: [sac, analytic]
object_sets:
  - name: ycb
    options: {root: ../../shared/assets/ycb}
    include: [005_*, 010_*]
trials_per_object: 1
protocol: efficientgrasp-v2
# Wall-clock budgets well above what a trial needs (RUTH's analytic IK ran past the default 60 s per solve on a
# loaded 2-core machine): the outcomes must not depend on how busy the machine is. Run limits, not in trial ids.
overrides: {solve_timeout_s: 900, propose_timeout_s: 900, trial_timeout_s: 3600}
output: ../runs/paper_table3-quick
workers: 2
