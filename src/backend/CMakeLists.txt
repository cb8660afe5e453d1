# aquaev_backend: triangulation, IMU pre-integration, Ceres factors, sliding-window estimator.
aquaev_add_library(backend
  SOURCES
    triangulation.cpp
    preintegration.cpp
    factors.cpp
    marginalization.cpp
    initialization.cpp
    estimator.cpp
    estimator_solve.cpp
    estimator_window.cpp
    estimator_recovery.cpp
    estimator_covariance.cpp
    covariance.cpp
  DEPS aquaev::core Eigen3::Eigen Ceres::ceres fmt::fmt ${OpenCV_LIBS}
)
