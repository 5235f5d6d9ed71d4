# The quickstart: both built-in grippers, random contacts + analytic IK, in MuJoCo, on embedded objects
# (no download). About 40 trials; a few minutes on 2 cores.
name: quickstart
seed: 0
simulators: [mujoco]
grippers: [barrett_bh8_280, parallel_jaw]
generators: [random]
ik_solvers: [analytic]
object_sets:
  - name: primitives
    count: 5
  - name: pybullet_data
    include: [duck, mug, teddy, bunny, lego]
trials_per_object: 2
protocol: efficientgrasp-v1
output: ../runs/quickstart
workers: 2
