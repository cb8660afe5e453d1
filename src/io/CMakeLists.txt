aquaev_add_library(io
  SOURCES
    yaml_params.cpp
  DEPS aquaev::core
  PRIVATE_DEPS yaml-cpp fmt::fmt
)
