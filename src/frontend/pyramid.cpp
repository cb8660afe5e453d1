#include "aquaev/frontend/pyramid.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <opencv2/video/tracking.hpp>

namespace aquaev::frontend {

PyramidSpec pyramid_spec(const KltOptions& a, const KltOptions& b) {
  return {std::max(a.win_size, b.win_size), std::max(a.max_level, b.max_level)};
}

Pyramid build_pyramid(const cv::Mat& image, const PyramidSpec& spec) {
  Pyramid pyr;
  cv::buildOpticalFlowPyramid(image, pyr, cv::Size(spec.win_size, spec.win_size), spec.max_level,
                              /*withDerivatives=*/true);
  return pyr;
}

namespace {

/// The 90th percentile (nearest rank below) of a non-empty list.
double p90(std::vector<double>& v) {
  const auto k = static_cast<std::ptrdiff_t>((v.size() * 9) / 10);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

}  // namespace

void MotionBound::update(std::vector<double> displacements_px) {
  if (displacements_px.empty()) return;
  bound_px_ = std::max(p90(displacements_px), bound_px_ * 0.5);
}

double capture_px(const KltOptions& o, int levels) {
  return static_cast<double>(o.win_size) / 4.0 * static_cast<double>(1 << levels);
}

int MotionBound::levels(const KltOptions& o) const {
  if (!o.adaptive_levels || bound_px_ < 0.0) return o.max_level;
  const double need = o.level_margin * bound_px_;
  int levels = 0;
  while (levels < o.max_level && capture_px(o, levels) < need) ++levels;
  return levels;
}

namespace {

void klt_pair(const Pyramid& a, const Pyramid& b, const std::vector<cv::Point2f>& p0,
              std::vector<cv::Point2f>& p1, const std::vector<cv::Point2f>& back_offset,
              std::vector<cv::Point2f>& p0_back, std::vector<unsigned char>& converged,
              std::vector<unsigned char>& ok, const KltOptions& o, int levels, double eps_fb_px) {
  const std::size_t n = p0.size();
  const cv::Size win(o.win_size, o.win_size);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, o.max_iterations,
                              o.epsilon);
  std::vector<unsigned char> st_fwd, st_bwd;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(a, b, p0, p1, st_fwd, err, win, levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW, o.min_eig_threshold);
  p0_back.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p0_back[i] = back_offset.empty() ? p1[i] : p1[i] + back_offset[i];
  }
  cv::calcOpticalFlowPyrLK(b, a, p1, p0_back, st_bwd, err, win, levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW, o.min_eig_threshold);
  ok.resize(n);
  converged.resize(n);
  const double eps2 = eps_fb_px * eps_fb_px;
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2f e = p0_back[i] - p0[i];
    converged[i] = st_fwd[i] != 0 && st_bwd[i] != 0 ? 1 : 0;
    ok[i] = converged[i] != 0 && static_cast<double>(e.dot(e)) <= eps2 ? 1 : 0;
  }
}

}  // namespace

int klt_forward_backward(const Pyramid& a, const Pyramid& b, const std::vector<cv::Point2f>& p0,
                         std::vector<cv::Point2f>& p1, const std::vector<cv::Point2f>& back_offset,
                         std::vector<cv::Point2f>& p0_back, std::vector<unsigned char>& converged,
                         std::vector<unsigned char>& ok, const KltOptions& o, int levels,
                         double eps_fb_px) {
  const std::vector<cv::Point2f> start = p1;
  klt_pair(a, b, p0, p1, back_offset, p0_back, converged, ok, o, levels, eps_fb_px);
  if (levels >= o.max_level) return 0;
  // The levels were chosen for displacements up to capture / margin. When the tracked points
  // moved further than that (90th percentile), the motion changed and the fewer levels may
  // have converged short of it: every point is tracked again.
  std::vector<double> moved;
  for (std::size_t i = 0; i < p0.size(); ++i) {
    if (ok[i] == 0) continue;
    const cv::Point2f d = p1[i] - start[i];
    moved.push_back(std::sqrt(static_cast<double>(d.dot(d))));
  }
  bool redo_all = false;
  if (!moved.empty()) redo_all = p90(moved) > capture_px(o, levels) / o.level_margin;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < p0.size(); ++i) {
    if (redo_all || ok[i] == 0) idx.push_back(i);
  }
  if (idx.empty()) return 0;
  std::vector<cv::Point2f> q0(idx.size()), q1(idx.size()), off, q0_back;
  if (!back_offset.empty()) off.resize(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) {
    q0[k] = p0[idx[k]];
    q1[k] = start[idx[k]];
    if (!off.empty()) off[k] = back_offset[idx[k]];
  }
  std::vector<unsigned char> conv2, ok2;
  klt_pair(a, b, q0, q1, off, q0_back, conv2, ok2, o, o.max_level, eps_fb_px);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    p1[idx[k]] = q1[k];
    p0_back[idx[k]] = q0_back[k];
    converged[idx[k]] = conv2[k];
    ok[idx[k]] = ok2[k];
  }
  return static_cast<int>(idx.size());
}

}  // namespace aquaev::frontend
