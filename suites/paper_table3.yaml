# The paper's Table III protocol (EfficientGrasp, Li et al. RA-L 2023, §VI-B): Robotiq-3F, BarrettHand BH8-280 and
# RUTH on the UR5; EfficientGrasp against UniGrasp, with random contacts as a floor; the learned IK (sac, as the
# paper) and the analytic solver; 16 YCB objects × 5 random poses; PyBullet (the paper's engine), MuJoCo and SAPIEN.
# The paper does not name its 16 objects. These are the 20 shipped YCB objects less the four that are largest or
# flattest for a 3-finger hand on a table (003_cracker_box, 019_pitcher_base: wider than the hands open; 037_scissors,
# 052_extra_large_clamp: 16 and 36 mm flat), so the same 16 every time.
# 3 backends × 3 grippers × 3 generators × 2 IK × 16 objects × 5 = 4320 trials (docs/reproduction/index.md: about
# 30 h on 2 busy cores). Every trial seed meets the same object pose on every backend, gripper, generator and IK.
#   egbench run suites/paper_table3.yaml --workers 2 && egbench report runs/paper_table3 --out runs/paper_table3/report
name: paper_table3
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
    include: [002_*, 004_*, 005_*, 006_*, 007_*, 008_*, 009_*, 010_*, 011_*, 012_*, 014_*, 021_*, 025_*, 036_*, 056_*,
              061_*]
trials_per_object: 5
protocol: efficientgrasp-v2
# Wall-clock budgets well above what a trial needs (RUTH's analytic IK ran past the default 60 s per solve on a
# loaded 2-core machine): the outcomes must not depend on how busy the machine is. Run limits, not in trial ids.
overrides: {solve_timeout_s: 900, propose_timeout_s: 900, trial_timeout_s: 3600}
output: ../runs/paper_table3
workers: 2
