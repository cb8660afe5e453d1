aquaev_add_library(viz
  SOURCES
    plot.cpp
  DEPS aquaev::core ${OpenCV_LIBS}
)
