# uwe-sim S03 (M.E.E): robot motion . trajectory complexity . texture complexity, as in the paper's
# Table I (E = easy, M = medium, H = high, H+ = extreme). See docs/simulator.md for every key.
name: uwe-sim/S03
description: "loop at medium speed with speed changes"
difficulty: M.E.E
duration_s: 25
seed: 103
motion:
  shape: loop
  speed_mps: 0.4
  speed_variation: 0.7
  yaw_amplitude_deg: 35
  yaw_period_s: 8
  tilt_amplitude_deg: 6
  tilt_period_s: 4
  altitude_amplitude_m: 0.1
scene:  # texture E: distinct sand, cobbles and boards; few corals, no cloth
  p_sand: 0.4
  p_cobble: 0.45
  p_coral: 0.15
  p_cloth: 0.0
  checkerboards: 2
  tag_boards: 2
water:
  light_level: 0.8
