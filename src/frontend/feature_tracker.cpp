#include "aquaev/frontend/feature_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "stopwatch.hpp"

namespace aquaev::frontend {

FeatureTracker::FeatureTracker(const TrackerOptions& options,
                               std::shared_ptr<const CameraModel> camera)
    : opt_(options), camera_(std::move(camera)) {}

void FeatureTracker::reset() {
  tracks_.clear();
  prev_pyramid_.clear();
  history_.clear();
  recent_.clear();
  motion_.reset();
}

TrackerStats FeatureTracker::process(const cv::Mat& image, const Pyramid& pyramid,
                                     bool resume_after_hold) {
  TrackerStats stats;
  stats.previous = static_cast<int>(tracks_.size());
  ++frame_;
  detail::Stopwatch sw;
  track_temporal(pyramid, stats, resume_after_hold);
  stats.klt_ms = sw.lap();
  thin_and_detect(image, stats);
  stats.detect_ms = sw.lap();
  prev_pyramid_ = pyramid;
  if (opt_.reference_span > 1) {
    history_.resize(static_cast<std::size_t>(opt_.reference_span));
    history_[static_cast<std::size_t>(frame_ % opt_.reference_span)] = pyramid;
  }
  remember_frame(pyramid);
  return stats;
}

void FeatureTracker::remember_frame(const Pyramid& pyramid) {
  if (opt_.resume_span <= 0) return;
  recent_.resize(static_cast<std::size_t>(opt_.resume_span));
  RecentFrame& r = recent_[static_cast<std::size_t>(frame_ % opt_.resume_span)];
  r.pyramid = pyramid;  // its level 0 is the image: the active pixels are counted on a resume
  r.uv.clear();
  for (const Track& t : tracks_) r.uv.emplace_back(t.id, t.uv);
  std::sort(r.uv.begin(), r.uv.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
}

bool FeatureTracker::resume_klt(const Pyramid& pyramid, std::vector<cv::Point2f>& p1,
                                std::vector<unsigned char>& converged,
                                std::vector<unsigned char>& ok, TrackerStats& stats) {
  // Each track is searched from the richest kept frame that saw it (ties: the newer one, whose
  // positions are closer to the held ones), started at its held position; one KLT per frame.
  const std::size_t n = tracks_.size();
  std::vector<int> from(n, 0);  // frames back from the last tracked one
  std::vector<cv::Point2f> start(n);
  const int span = std::min<int>(opt_.resume_span, static_cast<int>(frame_));
  const auto slot = [&](int back) -> const RecentFrame& {
    return recent_[static_cast<std::size_t>((frame_ - 1 - back) % opt_.resume_span)];
  };
  // Pixels above support_threshold of each kept frame (-1: empty slot), counted only here: a
  // resume is rare, and the images are the pyramids' level 0.
  std::vector<int> active(static_cast<std::size_t>(std::max(span, 0)), -1);
  const auto thr = static_cast<int>(std::floor(opt_.support_threshold));
  for (int k = 0; k < span; ++k) {
    const RecentFrame& r = slot(k);
    if (r.pyramid.empty()) continue;
    const cv::Mat& img = r.pyramid.front();
    int count = 0;
    for (int y = 0; y < img.rows; ++y) {
      const unsigned char* row = img.ptr<unsigned char>(y);
      for (int x = 0; x < img.cols; ++x) count += row[x] > thr ? 1 : 0;
    }
    active[static_cast<std::size_t>(k)] = count;
  }
  for (std::size_t i = 0; i < n; ++i) {
    int best_active = -1;
    start[i] = tracks_[i].uv;
    for (int k = 0; k < span; ++k) {
      const RecentFrame& r = slot(k);
      const int a = active[static_cast<std::size_t>(k)];
      if (a <= best_active) continue;
      const auto it = std::lower_bound(r.uv.begin(), r.uv.end(), tracks_[i].id,
                                       [](const std::pair<std::uint64_t, cv::Point2f>& e,
                                          std::uint64_t id) { return e.first < id; });
      if (it == r.uv.end() || it->first != tracks_[i].id) continue;
      best_active = a;
      from[i] = k;
      start[i] = it->second;
    }
  }
  if (std::all_of(from.begin(), from.end(), [](int k) { return k == 0; })) return false;
  p1.assign(n, cv::Point2f());
  converged.assign(n, 0);
  ok.assign(n, 0);
  for (int k = 0; k < span; ++k) {
    std::vector<std::size_t> idx;
    std::vector<cv::Point2f> q0, q1, back_pts;
    for (std::size_t i = 0; i < n; ++i) {
      if (from[i] != k) continue;
      idx.push_back(i);
      q0.push_back(start[i]);
      q1.push_back(tracks_[i].uv);
    }
    if (idx.empty()) continue;
    std::vector<unsigned char> c, o;
    const Pyramid& src = k == 0 ? prev_pyramid_ : slot(k).pyramid;
    klt_forward_backward(src, pyramid, q0, q1, {}, back_pts, c, o, opt_.klt, opt_.klt.max_level,
                         opt_.eps_fb_px);
    for (std::size_t j = 0; j < idx.size(); ++j) {
      p1[idx[j]] = q1[j];
      converged[idx[j]] = c[j];
      ok[idx[j]] = o[j];
    }
    if (k > 0) stats.resumed += static_cast<int>(idx.size());
    stats.resume_frames_back = std::max(stats.resume_frames_back, k);
  }
  return true;
}

void FeatureTracker::track_temporal(const Pyramid& pyramid, TrackerStats& stats, bool resume) {
  if (tracks_.empty() || prev_pyramid_.empty()) {
    tracks_.clear();
    return;
  }
  const std::size_t n = tracks_.size();
  std::vector<cv::Point2f> p0(n), p1, p0_back;
  for (std::size_t i = 0; i < n; ++i) p0[i] = tracks_[i].uv;
  // Forward from zero motion; the backward check starts at the result (zero motion again), so
  // it does not start where it should end.
  p1 = p0;
  std::vector<unsigned char> converged, ok;
  const bool resumed =
      resume && opt_.resume_span > 0 && resume_klt(pyramid, p1, converged, ok, stats);
  if (resumed) {
    stats.klt_levels = opt_.klt.max_level;
  } else {
    stats.klt_levels = motion_.levels(opt_.klt);
    stats.klt_retried = klt_forward_backward(prev_pyramid_, pyramid, p0, p1, {}, p0_back, converged,
                                             ok, opt_.klt, stats.klt_levels, opt_.eps_fb_px);
    if (opt_.reference_span > 1) refine_against_references(pyramid, p1, ok, stats);
  }

  std::vector<Track> kept;
  std::vector<Eigen::Vector2d> prev_xn;
  std::vector<cv::Point2f> prev_uv;
  kept.reserve(n);
  prev_xn.reserve(n);
  prev_uv.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d uv(p1[i].x, p1[i].y);
    Track t = tracks_[i];
    if (converged[i] == 0 || !camera_->in_image(uv, opt_.border_px) ||
        !camera_->undistort(uv, t.xn)) {
      ++stats.klt_failed;
      continue;
    }
    if (ok[i] == 0) {
      ++stats.fb_rejected;
      continue;
    }
    prev_xn.push_back(tracks_[i].xn);
    prev_uv.push_back(tracks_[i].uv);
    t.uv = p1[i];
    ++t.age;
    if (opt_.reference_span > 1 && (resumed || frame_ - t.ref_frame >= opt_.reference_span)) {
      t.ref_frame = frame_;
      t.ref_uv = t.uv;
    }
    kept.push_back(t);
  }
  tracks_ = std::move(kept);
  reject_static(prev_uv, stats);
  if (opt_.ransac) reject_ransac(prev_xn, stats);
  stats.tracked = static_cast<int>(tracks_.size());
}

void FeatureTracker::reject_static(const std::vector<cv::Point2f>& prev_uv, TrackerStats& stats) {
  if (tracks_.empty()) return;
  std::vector<double> flow(tracks_.size());
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    const cv::Point2f d = tracks_[i].uv - prev_uv[i];
    flow[i] = std::sqrt(static_cast<double>(d.dot(d)));
  }
  motion_.update(flow);
  const auto mid = flow.begin() + static_cast<std::ptrdiff_t>(flow.size() / 2);
  std::nth_element(flow.begin(), mid, flow.end());
  stats.median_flow_px = *mid;
  flow_px_ += *mid;
  if (opt_.static_motion_px <= 0.0) return;
  const double r2 = opt_.static_radius_px * opt_.static_radius_px;
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (Track& t : tracks_) {
    const cv::Point2f d = t.uv - t.still_uv;
    if (static_cast<double>(d.dot(d)) > r2) {  // it moves: the still period restarts here
      t.still_uv = t.uv;
      t.still_flow_px = flow_px_;
    } else if (flow_px_ - t.still_flow_px >= opt_.static_motion_px) {
      ++stats.static_rejected;
      continue;
    }
    kept.push_back(t);
  }
  tracks_ = std::move(kept);
}

void FeatureTracker::refine_against_references(const Pyramid& pyramid, std::vector<cv::Point2f>& p1,
                                               const std::vector<unsigned char>& ok,
                                               TrackerStats& stats) {
  // Group the tracks by reference frame (older than the previous frame: the previous frame is
  // the chain's own start, nothing to refine) and run one KLT per reference from the reference
  // position, started at the chained estimate.
  const auto span = static_cast<std::int64_t>(opt_.reference_span);
  const cv::Size win(opt_.klt.win_size, opt_.klt.win_size);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                              opt_.klt.max_iterations, opt_.klt.epsilon);
  const double max_shift2 = opt_.reference_max_shift_px * opt_.reference_max_shift_px;
  for (std::int64_t ref = frame_ - span + 1; ref < frame_ - 1; ++ref) {
    if (ref < 0) continue;
    const Pyramid& ref_pyr = history_[static_cast<std::size_t>(ref % span)];
    if (ref_pyr.empty()) continue;
    std::vector<std::size_t> idx;
    std::vector<cv::Point2f> a, b;
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      if (ok[i] == 0 || tracks_[i].ref_frame != ref) continue;
      idx.push_back(i);
      a.push_back(tracks_[i].ref_uv);
      b.push_back(p1[i]);
    }
    if (idx.empty()) continue;
    std::vector<unsigned char> st;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(ref_pyr, pyramid, a, b, st, err, win, opt_.reference_levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW, opt_.klt.min_eig_threshold);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const std::size_t i = idx[k];
      const cv::Point2f d = b[k] - p1[i];
      if (st[k] != 0 && static_cast<double>(d.dot(d)) <= max_shift2) {
        p1[i] = b[k];
        ++stats.refined;
      } else {
        // Keep the chained estimate; the reference restarts here (set by the caller's age test).
        tracks_[i].ref_frame = frame_ - span;
        ++stats.refine_rejected;
      }
    }
  }
}

void FeatureTracker::reject_ransac(std::vector<Eigen::Vector2d>& prev_xn, TrackerStats& stats) {
  constexpr std::size_t kMinPoints = 8;  // the 8-point algorithm's minimum
  if (tracks_.size() < kMinPoints) return;
  // Undistorted pixels of an ideal pinhole camera (focal lengths kept so the threshold is in px).
  std::vector<cv::Point2f> a(tracks_.size()), b(tracks_.size());
  const double fx = camera_->fx(), fy = camera_->fy();
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    a[i] = cv::Point2f(static_cast<float>(fx * prev_xn[i].x()),
                       static_cast<float>(fy * prev_xn[i].y()));
    b[i] = cv::Point2f(static_cast<float>(fx * tracks_[i].xn.x()),
                       static_cast<float>(fy * tracks_[i].xn.y()));
  }
  std::vector<unsigned char> inlier;
  const cv::Mat F = cv::findFundamentalMat(a, b, cv::FM_RANSAC, opt_.ransac_threshold_px,
                                           opt_.ransac_confidence, inlier);
  if (F.empty() || inlier.size() != tracks_.size()) return;  // degenerate: keep all
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    if (inlier[i] != 0) {
      kept.push_back(tracks_[i]);
    } else {
      ++stats.ransac_rejected;
    }
  }
  tracks_ = std::move(kept);
}

void FeatureTracker::thin_and_detect(const cv::Mat& image, TrackerStats& stats) {
  const int w = image.cols, h = image.rows;
  mask_.create(h, w, CV_8UC1);
  mask_.setTo(0);
  const int b = opt_.border_px;
  if (w - 2 * b > 0 && h - 2 * b > 0) mask_(cv::Rect(b, b, w - 2 * b, h - 2 * b)).setTo(255);

  // Longest tracks first; ties by id (older first) so the order is deterministic.
  std::vector<std::size_t> order(tracks_.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) {
    return tracks_[i].age != tracks_[j].age ? tracks_[i].age > tracks_[j].age
                                            : tracks_[i].id < tracks_[j].id;
  });
  const int radius = static_cast<int>(std::lround(opt_.min_distance_px));
  std::vector<Track> kept;
  kept.reserve(static_cast<std::size_t>(opt_.max_features));
  for (const std::size_t i : order) {
    const cv::Point p(static_cast<int>(std::lround(tracks_[i].uv.x)),
                      static_cast<int>(std::lround(tracks_[i].uv.y)));
    const bool inside = p.x >= 0 && p.y >= 0 && p.x < w && p.y < h;
    if (!inside || mask_.at<unsigned char>(p) == 0 ||
        static_cast<int>(kept.size()) >= opt_.max_features) {
      ++stats.thinned;
      continue;
    }
    kept.push_back(tracks_[i]);
    cv::circle(mask_, p, radius, cv::Scalar(0), cv::FILLED);
  }
  tracks_ = std::move(kept);

  const int wanted = opt_.max_features - static_cast<int>(tracks_.size());
  if (wanted <= 0) return;
  if (opt_.min_support_fraction > 0.0) {
    // Support: corners only where enough of the KLT window is active (mask_ &= support).
    cv::threshold(image, active_, opt_.support_threshold, 1.0, cv::THRESH_BINARY);
    const cv::Size win(opt_.klt.win_size, opt_.klt.win_size);
    cv::boxFilter(active_, density_, CV_32F, win, cv::Point(-1, -1), true, cv::BORDER_CONSTANT);
    cv::compare(density_, opt_.min_support_fraction, supported_, cv::CMP_GE);
    cv::bitwise_and(mask_, supported_, mask_);
  }
  std::vector<cv::Point2f> corners;
  detector_.detect(image, mask_, wanted, opt_.quality_level, opt_.min_distance_px, opt_.block_size,
                   corners);
  for (const auto& c : corners) {
    Track t;
    t.uv = c;
    t.still_uv = c;
    t.still_flow_px = flow_px_;
    if (!camera_->undistort(Eigen::Vector2d(c.x, c.y), t.xn)) continue;
    t.id = next_id_++;
    t.age = 0;
    t.ref_frame = frame_;
    t.ref_uv = c;
    tracks_.push_back(t);
    ++stats.detected;
  }
}

}  // namespace aquaev::frontend
