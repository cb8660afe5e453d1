# uwe-sim S04 (H.E.E): robot motion . trajectory complexity . texture complexity, as in the paper's
# Table I (E = easy, M = medium, H = high, H+ = extreme). See docs/simulator.md for every key.
name: uwe-sim/S04
description: "fast loop, stops and fast turns"
difficulty: H.E.E
duration_s: 25
seed: 104
motion:
  shape: loop
  speed_mps: 0.55
  speed_variation: 0.8
  yaw_amplitude_deg: 60
  yaw_period_s: 5
  tilt_amplitude_deg: 10
  tilt_period_s: 3
  altitude_amplitude_m: 0.15
scene:  # texture E: distinct sand, cobbles and boards; few corals, no cloth
  p_sand: 0.4
  p_cobble: 0.45
  p_coral: 0.15
  p_cloth: 0.0
  checkerboards: 2
  tag_boards: 2
water:
  light_level: 0.8
