# A plausible Kalibr camchain-imucam result for a stereo DAVIS346 rig (made-up numbers for the
# AquaEV tests, in the layout kalibr_calibrate_imu_camera writes). cam0 = left DAVIS, whose
# built-in IMU is the rig IMU; baseline ~6 cm.
cam0:
  T_cam_imu:
  - [0.99998396, -0.00315841, -0.00470108, 0.00082000]
  - [0.00312469, 0.99996946, -0.00716315, -0.00157000]
  - [0.00472356, 0.00714835, 0.99996329, -0.01386000]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.3614, 0.1427, 0.00052, -0.00031]
  distortion_model: radtan
  intrinsics: [254.37, 254.12, 171.48, 127.93]
  resolution: [346, 260]
  rostopic: /davis/left/image_raw
  timeshift_cam_imu: 0.0024317
cam1:
  T_cam_imu:
  - [0.99995296, -0.00889533, 0.00386610, -0.05900111]
  - [0.00888800, 0.99995868, 0.00191009, -0.00127035]
  - [-0.00388293, -0.00187564, 0.99999070, -0.01443875]
  - [0.0, 0.0, 0.0, 1.0]
  T_cn_cnm1:
  - [0.99994685, -0.00579821, 0.00852571, -0.05971200]
  - [0.00572060, 0.99994223, 0.00910005, 0.00042100]
  - [-0.00857798, -0.00905080, 0.99992225, -0.00058700]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.3552, 0.1338, -0.00047, 0.00068]
  distortion_model: radtan
  intrinsics: [252.91, 252.77, 175.06, 130.42]
  resolution: [346, 260]
  rostopic: /davis/right/image_raw
  timeshift_cam_imu: 0.0024502
