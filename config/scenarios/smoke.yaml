# Smoke scenario for tests: 3 s, easy motion over rich texture (docs/simulator.md).
name: smoke
description: "3 s slow loop over sand, cobbles and a checkerboard; for tests"
difficulty: E.E.E
duration_s: 3.0
seed: 7
scene:
  p_sand: 0.4
  p_cobble: 0.5
  p_coral: 0.1
  p_cloth: 0.0
motion:
  shape: loop
  speed_mps: 0.12
  speed_variation: 0.3
  extent_m: [0.6, 0.4]
  altitude_m: 1.1
  yaw_amplitude_deg: 10.0
  tilt_amplitude_deg: 2.0
