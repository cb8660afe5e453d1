# aquaev_representation: time surface (Eq. 1), structure-aware metric (Eqs. 2-6), dual-stage tau
# controller (Eqs. 7-16), and a synthetic moving-texture event generator for tests and benchmarks.
aquaev_add_library(representation
  SOURCES
    event_filter.cpp
    time_surface.cpp
    ts_metric.cpp
    synthetic_events.cpp
    bayes_opt.cpp
    tau_controller.cpp
    tau_curve.cpp
  DEPS aquaev::core ${OpenCV_LIBS} Threads::Threads
)
# Let sqrt vectorise (the library never reads errno).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(aquaev_representation PRIVATE -fno-math-errno)
endif()
