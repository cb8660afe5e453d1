# uwe-sim S02 (E.E.E): robot motion . trajectory complexity . texture complexity, as in the paper's
# Table I (E = easy, M = medium, H = high, H+ = extreme). See docs/simulator.md for every key.
name: uwe-sim/S02
description: "slow loop over rich texture, well lit"
difficulty: E.E.E
duration_s: 25
seed: 102
motion:
  shape: loop
  speed_mps: 0.2
  speed_variation: 0.4
  yaw_amplitude_deg: 15
  yaw_period_s: 12
  tilt_amplitude_deg: 3
  tilt_period_s: 5
  altitude_amplitude_m: 0.08
scene:  # texture E: distinct sand, cobbles and boards; few corals, no cloth
  p_sand: 0.4
  p_cobble: 0.45
  p_coral: 0.15
  p_cloth: 0.0
  checkerboards: 2
  tag_boards: 2
water:
  light_level: 1.0
