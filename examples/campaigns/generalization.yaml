# The trinocular bumper on many sceneries of the four environments.
# Seed 7 is a report campaign: no parameter of bumperlab was chosen on it
# (tune on examples/campaigns/tuning.yaml, seed 1).
version: 1
name: generalization
seed: 7                 # drives the sampling of every job's parameters and seed
jobs: 240               # sampled jobs (sweeps multiply)
base: {sensors: [{kind: trinocular}], ground_truth: exact}
sample:
  environment.preset: [corridor, workshop, basement, open-hall]
  environment.illumination: {uniform: [0.3, 1.5]}
  environment.wall_texture: [brick, gravel, concrete, plain]
  rig.distance_m: {uniform: [3.0, 7.0]}
  rig.lateral_m: {uniform: [-0.4, 0.4]}
  rig.yaw_deg: {uniform: [-20, 20]}
  rig.surface: [black, grey]
sweep:
  rig.model: [paper4]
bins: {rig.distance_m: [3, 4, 5, 6, 7]}   # how rows are grouped in the summary
