#include "aquaev/frontend/corner_detector.hpp"

#include <algorithm>
#include <cmath>

#include "aquaev/core/error.hpp"

namespace aquaev::frontend {

namespace {

/// 3x3 Sobel derivatives of the interior pixels (0 on the one-pixel border).
void sobel3(const cv::Mat& image, cv::Mat& dx, cv::Mat& dy) {
  const int w = image.cols, h = image.rows;
  dx.create(h, w, CV_16SC1);
  dy.create(h, w, CV_16SC1);
  dx.row(0).setTo(0);
  dy.row(0).setTo(0);
  dx.row(h - 1).setTo(0);
  dy.row(h - 1).setTo(0);
  for (int y = 1; y + 1 < h; ++y) {
    const std::uint8_t* __restrict up = image.ptr<std::uint8_t>(y - 1);
    const std::uint8_t* __restrict mid = image.ptr<std::uint8_t>(y);
    const std::uint8_t* __restrict down = image.ptr<std::uint8_t>(y + 1);
    std::int16_t* __restrict gx = dx.ptr<std::int16_t>(y);
    std::int16_t* __restrict gy = dy.ptr<std::int16_t>(y);
    gx[0] = gy[0] = gx[w - 1] = gy[w - 1] = 0;
    for (int x = 1; x + 1 < w; ++x) {
      const auto l = static_cast<std::int16_t>(up[x - 1] + 2 * mid[x - 1] + down[x - 1]);
      const auto r = static_cast<std::int16_t>(up[x + 1] + 2 * mid[x + 1] + down[x + 1]);
      const auto t = static_cast<std::int16_t>(up[x - 1] + 2 * up[x] + up[x + 1]);
      const auto b = static_cast<std::int16_t>(down[x - 1] + 2 * down[x] + down[x + 1]);
      gx[x] = static_cast<std::int16_t>(r - l);
      gy[x] = static_cast<std::int16_t>(b - t);
    }
  }
}

}  // namespace

void CornerDetector::detect(const cv::Mat& image, const cv::Mat& mask, int max_corners,
                            double quality_level, double min_distance, int block_size,
                            std::vector<cv::Point2f>& corners) {
  corners.clear();
  if (image.type() != CV_8UC1) throw InputError("corner detector: the image must be CV_8UC1");
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != image.size())) {
    throw InputError("corner detector: the mask must be CV_8UC1 of the image's size");
  }
  if (block_size < 1 || block_size % 2 == 0 || block_size > 43) {
    throw InputError("corner detector: block_size must be odd, between 1 and 43");
  }
  const int w = image.cols, h = image.rows;
  eig_.create(h, w, CV_32FC1);
  eig_.setTo(0);
  const int r = block_size / 2;
  const int lo = 1 + r;  // first pixel whose window holds interior derivatives only
  if (max_corners <= 0 || w < 2 * lo + 1 || h < 2 * lo + 1) return;

  sobel3(image, dx_, dy_);
  // Horizontal window sums of the products, then the vertical sum per pixel.
  sxx_.create(h, w, CV_32SC1);
  syy_.create(h, w, CV_32SC1);
  sxy_.create(h, w, CV_32SC1);
  // Products per row, then their horizontal window sums.
  prod_xx_.resize(static_cast<std::size_t>(w));
  prod_yy_.resize(static_cast<std::size_t>(w));
  prod_xy_.resize(static_cast<std::size_t>(w));
  for (int y = 1; y + 1 < h; ++y) {
    const std::int16_t* __restrict gx = dx_.ptr<std::int16_t>(y);
    const std::int16_t* __restrict gy = dy_.ptr<std::int16_t>(y);
    std::int32_t* __restrict pxx = prod_xx_.data();
    std::int32_t* __restrict pyy = prod_yy_.data();
    std::int32_t* __restrict pxy = prod_xy_.data();
    for (int x = 0; x < w; ++x) {
      const std::int32_t u = gx[x], v = gy[x];
      pxx[x] = u * u;
      pyy[x] = v * v;
      pxy[x] = u * v;
    }
    std::int32_t* __restrict xx = sxx_.ptr<std::int32_t>(y);
    std::int32_t* __restrict yy = syy_.ptr<std::int32_t>(y);
    std::int32_t* __restrict xy = sxy_.ptr<std::int32_t>(y);
    for (int x = lo; x + lo < w; ++x) {
      xx[x] = pxx[x - r];
      yy[x] = pyy[x - r];
      xy[x] = pxy[x - r];
    }
    for (int k = -r + 1; k <= r; ++k) {
      for (int x = lo; x + lo < w; ++x) {
        xx[x] += pxx[x + k];
        yy[x] += pyy[x + k];
        xy[x] += pxy[x + k];
      }
    }
  }
  // Vertical window sums into row buffers (plain loops the compiler vectorises), then the
  // smaller eigenvalue of [[a, b], [b, c]] per window pixel: (a + c) / 2 - sqrt(((a - c) / 2)^2
  // + b^2). Window sums stay below 2^31 for block_size < 45 (|d| <= 1020).
  col_xx_.resize(static_cast<std::size_t>(w));
  col_yy_.resize(static_cast<std::size_t>(w));
  col_xy_.resize(static_cast<std::size_t>(w));
  float max_response = 0.F;
  for (int y = lo; y + lo < h; ++y) {
    std::fill(col_xx_.begin(), col_xx_.end(), 0);
    std::fill(col_yy_.begin(), col_yy_.end(), 0);
    std::fill(col_xy_.begin(), col_xy_.end(), 0);
    std::int32_t* __restrict cxx = col_xx_.data();
    std::int32_t* __restrict cyy = col_yy_.data();
    std::int32_t* __restrict cxy = col_xy_.data();
    for (int k = -r; k <= r; ++k) {
      const std::int32_t* __restrict xx = sxx_.ptr<std::int32_t>(y + k);
      const std::int32_t* __restrict yy = syy_.ptr<std::int32_t>(y + k);
      const std::int32_t* __restrict xy = sxy_.ptr<std::int32_t>(y + k);
      for (int x = lo; x + lo < w; ++x) {
        cxx[x] += xx[x];
        cyy[x] += yy[x];
        cxy[x] += xy[x];
      }
    }
    float* __restrict out = eig_.ptr<float>(y);
    for (int x = lo; x + lo < w; ++x) {
      const float a = 0.5F * static_cast<float>(cxx[x]);
      const float c = 0.5F * static_cast<float>(cyy[x]);
      const float b = static_cast<float>(cxy[x]);
      const float d = a - c;
      out[x] = std::max(0.F, (a + c) - std::sqrt(d * d + b * b));
    }
    if (mask.empty()) {
      for (int x = lo; x + lo < w; ++x) max_response = std::max(max_response, out[x]);
    } else {
      const std::uint8_t* __restrict m = mask.ptr<std::uint8_t>(y);
      for (int x = lo; x + lo < w; ++x) {
        max_response = std::max(max_response, m[x] != 0 ? out[x] : 0.F);
      }
    }
  }
  if (max_response <= 0.F) return;

  // Candidates: above the threshold, under the mask, not smaller than any 8-neighbour.
  const auto threshold = static_cast<float>(quality_level * static_cast<double>(max_response));
  candidates_.clear();
  for (int y = lo; y + lo < h; ++y) {
    const float* up = eig_.ptr<float>(y - 1);
    const float* mid = eig_.ptr<float>(y);
    const float* down = eig_.ptr<float>(y + 1);
    const std::uint8_t* m = mask.empty() ? nullptr : mask.ptr<std::uint8_t>(y);
    for (int x = lo; x + lo < w; ++x) {
      const float v = mid[x];
      const float around =
          std::max(std::max(std::max(up[x - 1], up[x]), std::max(up[x + 1], mid[x - 1])),
                   std::max(std::max(mid[x + 1], down[x - 1]), std::max(down[x], down[x + 1])));
      // One branch, seldom taken (the tests combine without short-circuit).
      const bool keep = (v > threshold) & (m == nullptr || m[x] != 0) & (v >= around);
      if (keep) candidates_.emplace_back(v, y * w + x);
    }
  }
  std::sort(candidates_.begin(), candidates_.end(), [](const auto& p, const auto& q) {
    return p.first != q.first ? p.first > q.first : p.second > q.second;
  });

  // Greedy selection with a grid of min_distance cells.
  const double min_d = std::max(min_distance, 0.0);
  const double min_d2 = min_d * min_d;
  const int cell = std::max(1, static_cast<int>(std::ceil(min_d)));
  const int gw = (w + cell - 1) / cell, gh = (h + cell - 1) / cell;
  grid_.resize(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
  for (auto& g : grid_) g.clear();
  for (const auto& [v, idx] : candidates_) {
    const int x = idx % w, y = idx / w;
    const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
    const int cx = x / cell, cy = y / cell;
    bool free = true;
    if (min_d > 0.0) {
      for (int yy = std::max(0, cy - 1); free && yy <= std::min(gh - 1, cy + 1); ++yy) {
        for (int xx = std::max(0, cx - 1); free && xx <= std::min(gw - 1, cx + 1); ++xx) {
          for (const cv::Point2f& q : grid_[static_cast<std::size_t>(yy) * gw + xx]) {
            const cv::Point2f d = q - p;
            if (static_cast<double>(d.dot(d)) < min_d2) {
              free = false;
              break;
            }
          }
        }
      }
    }
    if (!free) continue;
    grid_[static_cast<std::size_t>(cy) * gw + cx].push_back(p);
    corners.push_back(p);
    if (static_cast<int>(corners.size()) >= max_corners) break;
  }
}

}  // namespace aquaev::frontend
