# One plan per trial judged the way each community judges it (issue 18): EfficientGrasp's lift-and-hold
# (efficientgrasp-v2), D(R,O)'s zero-gravity force test, DexGraspBench's force-closure test and tabletop lift
# (`main` branch numbers). Random contacts and the shipped EfficientGrasp model, analytic IK, on the 20 shared YCB
# objects, the four 3-finger grippers, floating, one trial per object, on every engine; each trial is observed and
# planned once and executed under every protocol (docs/protocols.md). 3 engines × 4 grippers × 2 generators × 20
# objects = 480 plans, × 4 protocols = 1920 rows. `egbench compare runs/protocols --by protocol` puts the protocols
# side by side; the run limits are raised (outside the trial id) so that a loaded machine does not time RUTH's IK out.
name: protocols
seed: 0
simulators: [mujoco, pybullet, sapien]
grippers: [robotiq_3f, barrett_bh8_280, kinova_kg3, ruth]
generators: [random, efficientgrasp]
ik_solvers: [analytic]
object_sets:
  - {name: ycb, options: {root: ../../shared/assets/ycb}}
trials_per_object: 1
protocol: [efficientgrasp-v2, dro-force-v1, dexgraspbench-fc-v1, dexgraspbench-lift-v1]
output: ../runs/protocols
workers: 2
overrides: {solve_timeout_s: 900, propose_timeout_s: 900, trial_timeout_s: 3600}
