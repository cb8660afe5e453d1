aquaev_add_library(core
  SOURCES
    camera.cpp
  DEPS Eigen3::Eigen
)
