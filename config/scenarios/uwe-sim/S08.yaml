# uwe-sim S08 (H+.H.E): robot motion . trajectory complexity . texture complexity, as in the paper's
# Table I (E = easy, M = medium, H = high, H+ = extreme). See docs/simulator.md for every key.
name: uwe-sim/S08
description: "extreme: free path at 0.55 m/s mean (peaks near 2 m/s), full stops, 90 deg yaw swings"
difficulty: H+.H.E
duration_s: 30
seed: 108
motion:
  shape: free
  speed_mps: 0.55
  speed_variation: 1.0
  yaw_amplitude_deg: 90
  yaw_period_s: 4
  tilt_amplitude_deg: 14
  tilt_period_s: 2.5
  altitude_amplitude_m: 0.2
scene:  # texture E: distinct sand, cobbles and boards; few corals, no cloth
  p_sand: 0.4
  p_cobble: 0.45
  p_coral: 0.15
  p_cloth: 0.0
  checkerboards: 2
  tag_boards: 2
water:
  light_level: 0.8
