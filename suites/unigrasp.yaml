# UniGrasp against EfficientGrasp and random contacts on the same trial seeds (issue 13): the 3-finger built-in
# grippers, floating, analytic IK, the 20 YCB test objects of the small dataset, MuJoCo. RUTH has closed loops,
# which UniGrasp cannot represent: its unigrasp trials end as unsupported_gripper, shown as "failed (0)".
# 4 grippers × 3 generators × 20 objects = 240 trials. `egbench results runs/unigrasp` prints the table.
name: unigrasp
seed: 0
simulators: [mujoco]
grippers: [robotiq_3f, barrett_bh8_280, kinova_kg3, ruth]
generators: [unigrasp, efficientgrasp, random]
ik_solvers: [analytic]
object_sets:
  - {name: ycb, options: {root: ../../shared/assets/ycb}}
trials_per_object: 1
protocol: efficientgrasp-v2
output: ../runs/unigrasp
workers: 1
