# The tri_jaw gripper (this distribution's egbench.grippers entry point) on two built-in primitives:
# 1 simulator × 1 gripper × 1 generator × 1 IK solver × 2 objects × 2 trials = 4 trials.
#   pip install ./examples/egbench-example-plugin
#   egbench run examples/egbench-example-plugin/tri_jaw_suite.yaml --no-record
name: tri_jaw_example
seed: 0
simulators: [mujoco]
grippers: [tri_jaw]
generators: [random]
ik_solvers: [analytic]
object_sets:
  - {name: primitives, count: 2}
trials_per_object: 2
overrides: {hold_s: 1.0}
