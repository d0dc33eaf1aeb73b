# The depth cameras against the 2D lidar's ground truth (the thesis' method),
# over many sceneries. A report campaign (seed 13).
version: 1
name: depth-sensors
seed: 13
jobs: 120
base:
  sensors: [{kind: kinect}, {kind: tof}, {kind: lidar2d}]
  ground_truth: lidar
sample:
  environment.preset: [corridor, workshop, basement, open-hall]
  environment.illumination: {uniform: [0.3, 1.5]}
  environment.daylight: [false, false, false, true]
  rig.distance_m: {uniform: [1.5, 7.0]}
  rig.lateral_m: {uniform: [-0.4, 0.4]}
  rig.yaw_deg: {uniform: [-20, 20]}
  rig.surface: [black, grey, white]
bins: {rig.distance_m: [1.5, 3, 4, 5, 7]}
