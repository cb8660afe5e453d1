# aquaev_pipeline: the running system. Header-only (the configuration aggregate) until Odometry lands.
add_library(aquaev_pipeline INTERFACE)
add_library(aquaev::pipeline ALIAS aquaev_pipeline)
target_link_libraries(aquaev_pipeline INTERFACE aquaev::core)
