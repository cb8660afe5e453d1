#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/viz/plot.hpp"

namespace aquaev::viz {
namespace {

/// Number of pixels whose colour is exactly c.
int count_color(const cv::Mat& img, const cv::Scalar& c) {
  int n = 0;
  for (int r = 0; r < img.rows; ++r) {
    for (int k = 0; k < img.cols; ++k) {
      const cv::Vec3b& p = img.at<cv::Vec3b>(r, k);
      if (p[0] == c[0] && p[1] == c[1] && p[2] == c[2]) ++n;
    }
  }
  return n;
}

int count_non_white(const cv::Mat& img) {
  int n = 0;
  for (int r = 0; r < img.rows; ++r) {
    for (int k = 0; k < img.cols; ++k) {
      const cv::Vec3b& p = img.at<cv::Vec3b>(r, k);
      if (p[0] != 255 || p[1] != 255 || p[2] != 255) ++n;
    }
  }
  return n;
}

Panel make_panel(const std::string& title, bool log_x = false, bool equal_axes = false) {
  Panel p;
  p.title = title;
  p.xlabel = "x label";
  p.ylabel = "y label";
  p.log_x = log_x;
  p.equal_axes = equal_axes;
  return p;
}

Series make_series(const std::string& label, std::vector<double> x, std::vector<double> y,
                   int color = -1, bool markers = false) {
  Series s;
  s.label = label;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  s.markers = markers;
  return s;
}

Panel sine_panel() {
  Panel p = make_panel("sine");
  Series s = make_series("sin", {}, {});
  for (int i = 0; i < 200; ++i) {
    s.x.push_back(i * 0.05);
    s.y.push_back(std::sin(i * 0.05));
  }
  p.series.push_back(s);
  return p;
}

TEST(VizPlot, ImageSizeFollowsGrid) {
  const std::vector<Panel> panels(5, sine_panel());
  const cv::Mat img = render(panels, 2, 300, 200);
  EXPECT_EQ(img.cols, 600);
  EXPECT_EQ(img.rows, 600);  // 3 rows
  EXPECT_EQ(img.type(), CV_8UC3);
}

TEST(VizPlot, CurveIsDrawnInItsPaletteColour) {
  const cv::Mat img = render({sine_panel()});
  EXPECT_GT(count_non_white(img), 1000);
  // The thick curve has many pixels of exactly the first palette colour.
  EXPECT_GT(count_color(img, palette_color(0)), 200);
  EXPECT_EQ(count_color(img, palette_color(3)), 0);
}

TEST(VizPlot, ExplicitColourIsUsed) {
  Panel p = sine_panel();
  p.series[0].color = 3;
  const cv::Mat img = render({p});
  EXPECT_GT(count_color(img, palette_color(3)), 200);
  EXPECT_EQ(count_color(img, palette_color(0)), 0);
}

TEST(VizPlot, NanInfEmptyAndDegenerateDoNotCrash) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Panel p = make_panel("bad");
  p.series.push_back(make_series("nan", {0, 1, 2, 3}, {1, nan, inf, 2}));
  p.series.push_back(make_series("empty", {}, {}));
  p.series.push_back(make_series("mismatch", {1, 2, 3}, {1}));
  Panel all_nan = make_panel("all nan");
  all_nan.series.push_back(make_series("n", {nan, nan}, {nan, 1}));
  Panel constant = make_panel("constant");
  constant.series.push_back(make_series("c", {5, 5, 5}, {2, 2, 2}, -1, true));
  Panel logx = make_panel("log", true);
  logx.vlines = {10.0, -1.0, nan};
  logx.series.push_back(make_series("l", {-1, 0, 1, 10, 100, 1e4}, {1, 2, 3, 4, 5, 6}));
  Panel nothing = make_panel("nothing");
  cv::Mat img;
  ASSERT_NO_THROW(img = render({p, all_nan, constant, logx, nothing}, 3));
  EXPECT_EQ(img.cols, 3 * 640);
  EXPECT_GT(count_non_white(img), 1000);
  ASSERT_NO_THROW(img = render({}));
  EXPECT_FALSE(img.empty());
}

TEST(VizPlot, EqualAxesKeepsSquaresSquare) {
  // A circle on a wide panel with equal axes: its pixel extent is the same in x and y.
  Panel p = make_panel("circle", false, true);
  Series s = make_series("", {}, {}, 2);
  for (int i = 0; i <= 360; ++i) {
    s.x.push_back(10.0 * std::cos(i * M_PI / 180));
    s.y.push_back(10.0 * std::sin(i * M_PI / 180));
  }
  p.series.push_back(s);
  const cv::Mat img = render({p}, 1, 800, 400);
  int xmin = img.cols, xmax = -1, ymin = img.rows, ymax = -1;
  const cv::Scalar c = palette_color(2);
  for (int r = 0; r < img.rows; ++r) {
    for (int k = 0; k < img.cols; ++k) {
      const cv::Vec3b& px = img.at<cv::Vec3b>(r, k);
      if (px[0] == c[0] && px[1] == c[1] && px[2] == c[2]) {
        xmin = std::min(xmin, k);
        xmax = std::max(xmax, k);
        ymin = std::min(ymin, r);
        ymax = std::max(ymax, r);
      }
    }
  }
  ASSERT_GT(xmax, xmin);
  EXPECT_NEAR(xmax - xmin, ymax - ymin, 4);
}

TEST(VizPlot, SavePngWritesReadableFileAndRejectsBadPath) {
  const auto path = std::filesystem::temp_directory_path() / "aquaev_test_viz_plot.png";
  save_png(path.string(), {sine_panel()}, 1, 320, 240);
  const cv::Mat back = cv::imread(path.string());
  EXPECT_EQ(back.cols, 320);
  EXPECT_EQ(back.rows, 240);
  std::filesystem::remove(path);
  EXPECT_THROW(save_png("/nonexistent_dir_aquaev/x.png", {sine_panel()}), InputError);
}

}  // namespace
}  // namespace aquaev::viz
