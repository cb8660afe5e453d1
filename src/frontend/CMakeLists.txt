# aquaev_frontend: temporal KLT tracking and disparity-prior stereo matching on time surfaces.
aquaev_add_library(frontend
  SOURCES
    corner_detector.cpp
    disparity_prior.cpp
    epipolar_offset.cpp
    feature_tracker.cpp
    frontend.cpp
    pyramid.cpp
    stereo_matcher.cpp
  DEPS aquaev::core ${OpenCV_LIBS}
)

# Let sqrt vectorise (the library never reads errno).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(aquaev_frontend PRIVATE -fno-math-errno)
endif()

# aquaev_frontend_synthetic: the textured-plane stereo scene used by the front end's tests and
# benchmarks (a fixture, not part of the pipeline).
aquaev_add_library(frontend_synthetic
  SOURCES
    synthetic_scene.cpp
  DEPS aquaev::frontend aquaev::core ${OpenCV_LIBS}
)
