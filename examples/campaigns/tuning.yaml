# The TUNING campaign: choose parameters here, never on a report campaign.
# The same distributions as generalization.yaml, another seed (1) and fewer
# jobs; rates measured here are not to be reported (README, "Which scenes
# chose what").
version: 1
name: tuning
seed: 1
jobs: 60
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
bins: {rig.distance_m: [3, 4, 5, 6, 7]}
