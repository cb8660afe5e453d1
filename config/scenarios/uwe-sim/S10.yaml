# uwe-sim S10 (H.H.H): robot motion . trajectory complexity . texture complexity, as in the paper's
# Table I (E = easy, M = medium, H = high, H+ = extreme). See docs/simulator.md for every key.
name: uwe-sim/S10
description: "fast free path over repetitive corals and cloth, dark"
difficulty: H.H.H
duration_s: 30
seed: 110
motion:
  shape: free
  speed_mps: 0.45
  speed_variation: 0.8
  yaw_amplitude_deg: 60
  yaw_period_s: 5
  tilt_amplitude_deg: 10
  tilt_period_s: 3
  altitude_amplitude_m: 0.15
scene:  # texture H: mostly repetitive corals and textureless cloth, dim and turbid
  p_sand: 0.15
  p_cobble: 0.15
  p_coral: 0.5
  p_cloth: 0.2
  checkerboards: 0
  tag_boards: 1
  coral_period_m: 0.04
water:
  light_level: 0.15
  attenuation_per_m: 0.45
  backscatter: 0.35
  caustic_amplitude: 0.35
