#pragma once
/// \file Small dependency-free line/scatter plots drawn with OpenCV (for report and test figures).
///
/// Example:
///   viz::Panel p;
///   p.title = "ATE"; p.xlabel = "t [s]"; p.ylabel = "error [m]";
///   viz::Series s; s.label = "est"; s.x = t; s.y = e;
///   p.series.push_back(s);
///   viz::save_png("ate.png", {p});
/// (Fill the structs by member rather than with designated initialisers: GCC's -Wextra warns
/// about every member left out of a designated initialiser.)

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace aquaev::viz {

/// One curve: points (x[i], y[i]); non-finite points are skipped and break the line.
struct Series {
  std::string label;      ///< legend text (no legend entry when empty)
  std::vector<double> x;  ///< abscissae (same length as y; extra entries of the longer are ignored)
  std::vector<double> y;  ///< ordinates
  int color = -1;         ///< index into the palette; -1 = next palette colour by series order
  bool markers = false;   ///< draw a small circle at every point
  bool line = true;       ///< join consecutive finite points
  int thickness = 2;      ///< line width [px] (markers scale with it)
};

/// One plot area with axes, ticks, labels and a legend.
struct Panel {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  bool log_x = false;          ///< logarithmic x axis (points with x <= 0 are skipped)
  bool equal_axes = false;     ///< same metres per pixel on both axes (top views of trajectories)
  std::vector<double> vlines;  ///< vertical marker lines at these x values (dashed grey)
};

/// Number of colours in the palette (Series::color is taken modulo this).
int palette_size();
/// Palette colour i (BGR), i taken modulo palette_size().
cv::Scalar palette_color(int i);

/// Renders panels in a grid (row-major, `cols` per row) into a BGR image: white background,
/// axes with ticks and numbers, legend.
cv::Mat render(const std::vector<Panel>& panels, int cols = 1, int panel_width = 640,
               int panel_height = 420);

/// Writes render(...) to a PNG; throws InputError when the file cannot be written.
void save_png(const std::string& path, const std::vector<Panel>& panels, int cols = 1,
              int panel_width = 640, int panel_height = 420);

}  // namespace aquaev::viz
