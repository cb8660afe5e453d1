# Ranges of `aquaev bench robustness` (docs/benchmarks.md, docs/simulator.md "Randomised
# scenarios"). Each seed draws one sequence: every quantity below is drawn from its own random
# stream (seed + the quantity's name), so the same seed gives the same sequence on any machine and
# changing one range does not change the others' draws. Read strictly: unknown keys are errors.
#
# A range is {min, max, dist}: dist `uniform` (default) or `log_uniform` (uniform in log; min > 0);
# min == max makes the quantity a constant. Counts (scene.boards, motion.stops, events.hot_pixels)
# are uniform integers in [min, max].
#
# The ranges are wide around a new user's data (issue #13): a different simulator, DAVIS346-like
# stereo at 346 x 260, f 300-315 px, radtan k1 -0.12..0.06, 1-3 deg mount tilt, baseline
# 0.10-0.15 m, background activity ~0.2 Hz per pixel and ~4x that in dim light, a few hot
# pixels, survey speeds 0.1-0.45 m/s with hovers and ~2 s full stops, IMU turn-on biases. They are
# not centred on the uwe-sim defaults (f 250 px, baseline 0.2 m, BA 0.1 Hz, light 1, 0.15-0.55 m/s).

duration_s: 20.0  # of each sequence; --duration overrides

camera:  # both cameras 346 x 260; the right camera's distortion is drawn on its own
  focal_px: {min: 200.0, max: 420.0}            # left fx [px]
  aspect: {min: -0.005, max: 0.005}             # fy / fx - 1, per camera
  right_focal_rel: {min: -0.01, max: 0.01}      # right fx / left fx - 1
  principal_offset_px: {min: -6.0, max: 6.0}    # cx - 172.5 and cy - 129.5, each drawn, per camera
  k1: {min: -0.15, max: 0.08}                   # radtan k1, per camera
  k2: {min: -0.03, max: 0.03}                   # radtan k2, per camera
  p: {min: -0.001, max: 0.001}                  # radtan p1 and p2, each drawn, per camera

rig:
  baseline_m: {min: 0.08, max: 0.25}
  mount_tilt_deg: {min: 0.0, max: 3.0}          # left camera axis vs straight down; direction uniform
  mount_yaw_deg: {min: -3.0, max: 3.0}          # about the optical axis
  stereo_rotation_deg: {min: -0.5, max: 0.5}    # each angle of the right camera vs the left
  lever_arm_m: {min: -0.12, max: 0.12}          # each component of the left camera in the IMU frame

scene:  # the four material weights are normalised by the simulator
  p_sand: {min: 0.1, max: 1.0}
  p_cobble: {min: 0.0, max: 1.0}
  p_coral: {min: 0.0, max: 0.5}                 # repetitive lattice (stereo ambiguity)
  p_cloth: {min: 0.0, max: 0.3}                 # textureless
  coral_period_m: {min: 0.04, max: 0.07}
  boards: {min: 0, max: 1}                      # checkerboards and tag boards, each drawn (count)
  relief_m: {min: 0.0, max: 0.08}

water:
  light_level: {min: 0.2, max: 1.0}             # dim (0.2) to well lit (1)
  attenuation_per_m: {min: 0.2, max: 0.7}       # turbidity
  backscatter: {min: 0.1, max: 0.6}
  caustic_amplitude: {min: 0.05, max: 0.3}      # weak to moderate caustics

motion:
  shape: {line: 1.0, loop: 1.0, cross: 1.0, free: 1.0}  # relative weights of the path shapes
  speed_mps: {min: 0.08, max: 0.45}             # mean speed while moving
  speed_variation: {min: 0.0, max: 0.6}
  speed_period_s: {min: 6.0, max: 14.0}
  extent_x_m: {min: 0.8, max: 1.5}              # half extents of the path
  extent_y_m: {min: 0.4, max: 1.0}
  altitude_m: {min: 0.7, max: 1.8}
  altitude_amplitude_m: {min: 0.0, max: 0.15}
  yaw_amplitude_deg: {min: 5.0, max: 40.0}
  yaw_period_s: {min: 8.0, max: 20.0}
  tilt_amplitude_deg: {min: 1.0, max: 5.0}      # roll / pitch oscillation of the body
  tilt_period_s: {min: 3.0, max: 8.0}
  start_hover_s: {min: 0.0, max: 2.0}           # standing still at the start
  stops: {min: 0, max: 3}                       # full stops inside the sequence (count)
  stop_duration_s: {min: 1.0, max: 3.0}         # each stop's standing time, drawn by the simulator
  stop_ramp_s: {min: 0.6, max: 1.5}             # deceleration / acceleration time

events:
  contrast: {min: 0.2, max: 0.4}                # ON threshold (log intensity)
  contrast_off_rel: {min: -0.1, max: 0.1}       # OFF threshold / ON threshold - 1
  threshold_mismatch: {min: 0.02, max: 0.06}
  refractory_us: {min: 10.0, max: 200.0, dist: log_uniform}
  ba_rate_hz: {min: 0.05, max: 0.5, dist: log_uniform}  # background activity per pixel at light 1
  ba_light_exponent: {min: 0.86, max: 0.86}     # BA x light^-0.86: 4x at light 0.2 (0.05-2 Hz)
  hot_pixels: {min: 0, max: 20}                 # count
  hot_pixel_rate_hz: {min: 50.0, max: 500.0, dist: log_uniform}

imu:
  acc_noise_density: {min: 0.0015, max: 0.004}  # m/s^2/sqrt(Hz)
  gyro_noise_density: {min: 0.0001, max: 0.0004}  # rad/s/sqrt(Hz)
  initial_acc_bias: {min: 0.02, max: 0.2}       # sigma per axis of the turn-on bias [m/s^2]
  initial_gyro_bias: {min: 0.002, max: 0.02}    # sigma per axis of the turn-on bias [rad/s]

calibration_error:  # the calibration given to the SLAM vs the simulated truth (0 = exact)
  focal_rel: {min: -0.01, max: 0.01}            # fx and fy scaled by 1 + e, per camera
  principal_point_px: {min: -2.0, max: 2.0}     # added to cx and to cy, each drawn, per camera
  extrinsic_rotation_deg: {min: -0.5, max: 0.5} # added to each angle of the camera-IMU rotation
  stereo_rotation_deg: {min: -0.05, max: 0.05}  # added to each angle of the stereo rotation
