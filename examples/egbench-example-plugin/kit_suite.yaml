# The example IK solver and simulator in a suite: 1 simulator × 1 generator × 1 solver × 2 cubes × 1 trial.
#   pip install ./examples/egbench-example-plugin
#   egbench run examples/egbench-example-plugin/kit_suite.yaml --no-record
name: example_kit
seed: 0
simulators:
  - name: noisy_mujoco_example
    options: {depth_noise_m: 0.001}
grippers: [parallel_jaw]
generators: [antipodal_example]
ik_solvers: [rigid_example]
object_sets:
  - name: cubes_example
    options: {count: 2}
trials_per_object: 1
overrides: {hold_s: 1.0}
