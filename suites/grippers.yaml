# Every built-in gripper, floating and on the UR5, random contacts + analytic IK, on primitives in MuJoCo.
name: grippers
seed: 0
simulators: [mujoco]
grippers:
  - {name: barrett_bh8_280, arm: floating}
  - {name: barrett_bh8_280, arm: ur5}
  - {name: robotiq_3f, arm: floating}
  - {name: robotiq_3f, arm: ur5}
  - {name: kinova_kg3, arm: floating}
  - {name: kinova_kg3, arm: ur5}
  - {name: ruth, arm: floating}
  - {name: ruth, arm: ur5}
  - {name: parallel_jaw, arm: floating}
  - {name: parallel_jaw, arm: ur5}
  - {name: four_finger, arm: floating}
  - {name: four_finger, arm: ur5}
generators: [random]
ik_solvers: [analytic]
object_sets:
  - {name: primitives, count: 5}
trials_per_object: 2
protocol: efficientgrasp-v1
output: ../runs/grippers
workers: 2
