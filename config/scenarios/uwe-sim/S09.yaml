# uwe-sim S09 (M.M.M): robot motion . trajectory complexity . texture complexity, as in the paper's
# Table I (E = easy, M = medium, H = high, H+ = extreme). See docs/simulator.md for every key.
name: uwe-sim/S09
description: "medium-speed figure eight over corals and cloth, dimmer"
difficulty: M.M.M
duration_s: 30
seed: 109
motion:
  shape: cross
  speed_mps: 0.4
  speed_variation: 0.7
  yaw_amplitude_deg: 35
  yaw_period_s: 8
  tilt_amplitude_deg: 6
  tilt_period_s: 4
  altitude_amplitude_m: 0.1
scene:  # texture M: more repetitive corals, a white cloth
  p_sand: 0.3
  p_cobble: 0.25
  p_coral: 0.35
  p_cloth: 0.1
  checkerboards: 1
  tag_boards: 1
water:
  light_level: 0.4
  attenuation_per_m: 0.35
