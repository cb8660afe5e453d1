aquaev_add_library(viz
  SOURCES
    plot.cpp
    tracks.cpp
  DEPS aquaev::core ${OpenCV_LIBS}
)
