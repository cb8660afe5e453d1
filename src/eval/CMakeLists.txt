# aquaev_eval: trajectory files, association, alignment, ATE/RPE (evo-compatible), plots.
aquaev_add_library(eval
  SOURCES
    trajectory.cpp
    metrics.cpp
  DEPS aquaev::core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt
)

# Figures of an evaluation (kept apart so that aquaev_eval itself does not need OpenCV).
aquaev_add_library(eval_plot
  SOURCES
    plot.cpp
  DEPS aquaev::eval aquaev::viz
)
