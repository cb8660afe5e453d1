aquaev_add_test(test_frontend
  SOURCES
    test_frontend_prior.cpp
    test_frontend_tracker.cpp
    test_frontend_stereo.cpp
    test_frontend_frontend.cpp
    test_frontend_epipolar_offset.cpp
    test_frontend_corners.cpp
    test_frontend_pyramid.cpp
  DEPS aquaev::frontend aquaev::frontend_synthetic
)
