# The live queue and overload policy, and the live input against the offline reader (no ROS).
aquaev_add_test(test_pipeline_live SOURCES test_pipeline_live.cpp
  DEPS aquaev::pipeline_live aquaev::representation aquaev::io)
# The bounded store of landmarks that left the estimator's window (issue #16).
aquaev_add_test(test_pipeline_map_archive SOURCES test_map_archive.cpp DEPS aquaev::pipeline)
# summary.json: the keys a run writes.
aquaev_add_test(test_pipeline_run_summary SOURCES test_run_summary.cpp DEPS aquaev::pipeline_run)
# The IMU change test that confirms a resume on a sparse surface (docs/pipeline.md).
aquaev_add_test(test_pipeline_imu_change SOURCES test_imu_change.cpp DEPS aquaev::pipeline)
