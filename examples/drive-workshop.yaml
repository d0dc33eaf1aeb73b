# A drive (CONTRACT 1.1 motion): the truck starts 8 m before the paper4 rig in
# the workshop at 1.39 m/s (50 % of its rated 2.78 m/s), renders 15 frames a
# second and ends at standstill after a STOP (or after 15 s).
version: 1
name: drive-workshop
seed: 21
environment:
  preset: workshop
  wall_texture: brick
  floor_texture: concrete
rig:
  model: paper4
  distance_m: 8.0
sensors:
  - kind: trinocular
    name: trino
    method: sparse-edge
    pairs: both
ground_truth: exact
vehicle:
  speed_mps: 2.78
  braking_distance_m: 5.0
  truck_reaction_s: 0.1
motion:
  speed_mps: 1.39
  slow_speed_mps: 0.7
  start_m: 0.0
  until: stop
  duration_s: 15.0
  frame_rate_hz: 15
  odometry: {sigma_per_m: 0.01, yaw_sigma_deg_per_m: 0.1}
  auto_restart: false
