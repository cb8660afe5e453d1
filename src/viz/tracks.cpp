#include "aquaev/viz/tracks.hpp"

#include <opencv2/imgproc.hpp>

namespace aquaev::viz {

cv::Mat draw_stereo_tracks(const cv::Mat& ts_left, const cv::Mat& ts_right,
                           const FrameTracks& tracks, const cv::Scalar& match_colour,
                           const std::string& label) {
  cv::Mat row, bgr;
  if (ts_right.empty()) {
    row = ts_left;
  } else {
    cv::hconcat(ts_left, ts_right, row);
  }
  cv::cvtColor(row, bgr, cv::COLOR_GRAY2BGR);
  const float off = static_cast<float>(ts_left.cols);
  for (const auto& f : tracks.features) {
    const cv::Point2f pl(static_cast<float>(f.uv_left.x()), static_cast<float>(f.uv_left.y()));
    cv::circle(bgr, pl, 2, cv::Scalar(0, 220, 255), 1, cv::LINE_AA);
    if (!f.uv_right || ts_right.empty()) continue;
    const cv::Point2f pr(static_cast<float>(f.uv_right->x()) + off,
                         static_cast<float>(f.uv_right->y()));
    cv::line(bgr, pl, pr, match_colour, 1, cv::LINE_AA);
    cv::circle(bgr, pr, 2, match_colour, 1, cv::LINE_AA);
  }
  if (!label.empty()) {
    cv::putText(bgr, label, cv::Point(6, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return bgr;
}

}  // namespace aquaev::viz
