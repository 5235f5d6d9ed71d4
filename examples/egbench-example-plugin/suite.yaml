# The example plugins next to the built-in random generator: 2 generators × 3 cubes × 2 trials = 12 trials.
#   pip install ./examples/egbench-example-plugin
#   egbench run examples/egbench-example-plugin/suite.yaml --no-record
name: example_plugin
seed: 0
simulators: [mujoco]
grippers: [parallel_jaw]
generators:
  - random
  - name: antipodal_example
    options: {candidates: 256, top_k: 20}
ik_solvers: [analytic]
object_sets:
  - name: cubes_example
    options: {count: 3, min_size: 0.04, max_size: 0.07}
trials_per_object: 2
