# Empty scenes (no rig) in every environment: every STOP is a false STOP.
# summary.json's decisions[sensor].empty_scenes.stop_rate_ci is the
# false-STOP rate with its 95 % interval. A report campaign (seed 11).
version: 1
name: empty
seed: 11
jobs: 120
base:
  rig: {model: none}
  sensors: [{kind: trinocular}, {kind: kinect}, {kind: tof}]
  ground_truth: exact
sample:
  environment.preset: [corridor, workshop, basement, open-hall]
  environment.illumination: {uniform: [0.3, 1.5]}
  environment.wall_texture: [brick, gravel, concrete, plain]
  environment.floor_texture: [concrete, tiles, plain]
