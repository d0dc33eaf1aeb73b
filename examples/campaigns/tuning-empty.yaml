# TUNING set of empty scenes (seed 2; the report's empty.yaml uses seed 11).
version: 1
name: tuning-empty
seed: 2
jobs: 24
base:
  rig: {model: none}
  sensors: [{kind: trinocular}]
  ground_truth: exact
sample:
  environment.preset: [corridor, workshop, basement, open-hall]
  environment.illumination: {uniform: [0.3, 1.5]}
  environment.wall_texture: [brick, gravel, concrete, plain]
  environment.floor_texture: [concrete, tiles, plain]
