# One plan per trial judged the way each community judges it (issue 18): EfficientGrasp's lift-and-hold
# (efficientgrasp-v2), D(R,O)'s zero-gravity force test, DexGraspBench's force-closure test and tabletop lift
# (`main` branch numbers). Random contacts + analytic IK on the 20 shared YCB objects, the four 3-finger grippers,
# floating, one trial per object; each trial is observed and planned once and executed under every protocol
# (docs/protocols.md). 4 grippers × 20 objects × 4 protocols = 320 rows. Add pybullet and sapien to `simulators`
# for the per-engine table; `egbench compare runs/protocols --by protocol` puts the protocols side by side.
name: protocols
seed: 0
simulators: [mujoco]
grippers: [robotiq_3f, barrett_bh8_280, kinova_kg3, ruth]
generators: [random]
ik_solvers: [analytic]
object_sets:
  - {name: ycb, options: {root: ../../shared/assets/ycb}}
trials_per_object: 1
protocol: [efficientgrasp-v2, dro-force-v1, dexgraspbench-fc-v1, dexgraspbench-lift-v1]
output: ../runs/protocols
workers: 1
