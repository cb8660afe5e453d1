#include "aquaev/frontend/frontend.hpp"

#include <string>

#include <opencv2/imgproc.hpp>

#include "aquaev/core/error.hpp"

#include "stopwatch.hpp"

namespace aquaev::frontend {

Frontend::Frontend(const FrontendOptions& options, const StereoRig& rig)
    : opt_(options),
      rig_(rig),
      spec_(pyramid_spec(options.tracker.klt, options.stereo.klt)),
      tracker_(options.tracker, rig.left),
      matcher_(options.stereo, rig) {
  if (!rig_.left) throw InputError("frontend: the stereo rig has no left camera");
  if (opt_.stereo_enabled && !rig_.right) {
    throw InputError("frontend: stereo_enabled but the rig has no right camera");
  }
}

void Frontend::reset() {
  tracker_.reset();
  matcher_.reset();
}

void Frontend::check_image(const cv::Mat& image, const CameraModel& camera,
                           const char* which) const {
  if (image.type() != CV_8UC1) {
    throw InputError(std::string("frontend: the ") + which +
                     " time surface must be an 8-bit single-channel image");
  }
  if (image.cols != camera.width() || image.rows != camera.height()) {
    throw InputError(std::string("frontend: the ") + which + " time surface is " +
                     std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " but the camera is " + std::to_string(camera.width()) + "x" +
                     std::to_string(camera.height()));
  }
}

const cv::Mat& Frontend::smoothed(const cv::Mat& image, cv::Mat& scratch) const {
  if (opt_.smooth_sigma_px <= 0.0) return image;
  cv::GaussianBlur(image, scratch, cv::Size(), opt_.smooth_sigma_px, opt_.smooth_sigma_px,
                   cv::BORDER_REPLICATE);
  return scratch;
}

FrameTracks Frontend::process(TimeNs t_ns, const cv::Mat& ts_left, const cv::Mat& ts_right,
                              bool resume_after_hold) {
  detail::Stopwatch total;
  detail::Stopwatch sw;
  stats_ = FrontendStats{};
  check_image(ts_left, *rig_.left, "left");
  const bool stereo = opt_.stereo_enabled && !ts_right.empty();
  if (stereo) check_image(ts_right, *rig_.right, "right");

  const cv::Mat& img_left = smoothed(ts_left, smooth_left_);
  const Pyramid left = build_pyramid(img_left, spec_);
  stats_.pyramid_ms = sw.lap();
  stats_.tracker = tracker_.process(img_left, left, resume_after_hold);
  const std::vector<Track>& tracks = tracker_.tracks();

  std::vector<StereoMatch> matches;
  if (stereo) {
    sw.lap();
    const Pyramid right = build_pyramid(smoothed(ts_right, smooth_right_), spec_);
    stats_.pyramid_ms += sw.lap();
    std::vector<StereoQuery> queries(tracks.size());
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      queries[i] = {tracks[i].id, tracks[i].uv, tracks[i].xn};
    }
    matches = matcher_.match(queries, left, right, stats_.stereo);
  }

  FrameTracks out;
  out.t_ns = t_ns;
  out.features.resize(tracks.size());
  starts_.assign(tracks.size(), cv::Point2f(-1.F, -1.F));
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    FeatureObservation& f = out.features[i];
    f.id = tracks[i].id;
    f.uv_left = Eigen::Vector2d(tracks[i].uv.x, tracks[i].uv.y);
    f.xn_left = tracks[i].xn;
    f.age = tracks[i].age;
    if (!matches.empty()) {
      starts_[i] = matches[i].start;
      if (matches[i].ok) {
        f.uv_right = Eigen::Vector2d(matches[i].uv_right.x, matches[i].uv_right.y);
        f.xn_right = matches[i].xn_right;
      }
    }
  }
  stats_.features = static_cast<int>(out.features.size());
  stats_.stereo_matched = out.stereo_count();
  stats_.total_ms = total.lap();
  return out;
}

}  // namespace aquaev::frontend
