#include "aquaev/representation/time_surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "aquaev/core/error.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace aquaev::representation {

namespace {

/// floor(a / b) for b > 0.
std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  if ((a % b) != 0 && a < 0) --q;
  return q;
}

constexpr float kLog2e = 1.4426950408889634f;
constexpr float kMinExponent = -30.0f;  // 255 * 2^-30 rounds to 0
// 2^f = exp(f ln2) on [-0.5, 0.5]: Taylor to degree 5, relative error < 3e-6 (< 0.001 LSB).
constexpr float kC1 = 0.69314718f, kC2 = 0.24022651f, kC3 = 0.05550411f, kC4 = 0.00961813f,
                kC5 = 0.00133336f;
constexpr std::int32_t kNeverStamp = -(1 << 30);

inline std::uint8_t decay_scalar(std::int32_t stamp, std::int32_t ref, float k) {
  if (stamp == kNeverStamp) return 0;
  std::int32_t age = ref - stamp;
  if (age < 0) age = 0;
  float t = std::max(static_cast<float>(age) * k, kMinExponent);
  const float n = std::nearbyint(t);
  const float f = t - n;
  const float p = 1.0f + f * (kC1 + f * (kC2 + f * (kC3 + f * (kC4 + f * kC5))));
  const float e = std::ldexp(p, static_cast<int>(n)) * 255.0f;
  return static_cast<std::uint8_t>(std::nearbyint(e));
}

}  // namespace

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define AQUAEV_HAVE_AVX2_PATH 1
__attribute__((target("avx2,fma"), always_inline)) inline __m256i decay8(const std::int32_t* s,
                                                                         __m256i vref, __m256 vk) {
  const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s));
  const __m256i age = _mm256_max_epi32(_mm256_sub_epi32(vref, v), _mm256_setzero_si256());
  const __m256i never = _mm256_cmpeq_epi32(v, _mm256_set1_epi32(kNeverStamp));
  const __m256 t =
      _mm256_max_ps(_mm256_mul_ps(_mm256_cvtepi32_ps(age), vk), _mm256_set1_ps(kMinExponent));
  const __m256i ni = _mm256_cvtps_epi32(t);
  const __m256 f = _mm256_sub_ps(t, _mm256_cvtepi32_ps(ni));
  __m256 p = _mm256_fmadd_ps(f, _mm256_set1_ps(kC5), _mm256_set1_ps(kC4));
  p = _mm256_fmadd_ps(f, p, _mm256_set1_ps(kC3));
  p = _mm256_fmadd_ps(f, p, _mm256_set1_ps(kC2));
  p = _mm256_fmadd_ps(f, p, _mm256_set1_ps(kC1));
  p = _mm256_fmadd_ps(f, p, _mm256_set1_ps(1.0f));
  const __m256 scale =
      _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(ni, _mm256_set1_epi32(127)), 23));
  const __m256i r =
      _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_mul_ps(p, scale), _mm256_set1_ps(255.0f)));
  return _mm256_andnot_si256(never, r);
}

/// The same computation 8 pixels wide (AVX2 + FMA); chosen at run time when the CPU has it.
__attribute__((target("avx2,fma"))) int render_avx2(const std::int32_t* stamps, int n,
                                                    std::int32_t ref_us, float k,
                                                    std::uint8_t* out) {
  const __m256i vref = _mm256_set1_epi32(ref_us);
  const __m256 vk = _mm256_set1_ps(k);
  int i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m256i a = decay8(stamps + i, vref, vk), b = decay8(stamps + i + 8, vref, vk),
                  c = decay8(stamps + i + 16, vref, vk), d = decay8(stamps + i + 24, vref, vk);
    // packs work per 128-bit lane: fix the order with one cross-lane permute at the end.
    const __m256i ab = _mm256_packs_epi32(a, b), cd = _mm256_packs_epi32(c, d);
    const __m256i bytes = _mm256_packus_epi16(ab, cd);
    const __m256i fixed =
        _mm256_permutevar8x32_epi32(bytes, _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), fixed);
  }
  return i;
}
#endif

void render_row_u8(const std::int32_t* stamps, int n, std::int32_t ref_us, float neg_inv_tau_us,
                   std::uint8_t* out) {
  const float k = neg_inv_tau_us * kLog2e;  // exponent in base 2
  int i = 0;
#if defined(AQUAEV_HAVE_AVX2_PATH)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    i = render_avx2(stamps, n, ref_us, k, out);
    for (; i < n; ++i) out[i] = decay_scalar(stamps[i], ref_us, k);
    return;
  }
#endif
#if defined(__SSE2__)
  const __m128i vref = _mm_set1_epi32(ref_us);
  const __m128i vnever = _mm_set1_epi32(kNeverStamp);
  const __m128i v127 = _mm_set1_epi32(127);
  const __m128 vk = _mm_set1_ps(k);
  const __m128 vmin = _mm_set1_ps(kMinExponent);
  const __m128 v255 = _mm_set1_ps(255.0f);
  const __m128 one = _mm_set1_ps(1.0f);
  const __m128 c1 = _mm_set1_ps(kC1), c2 = _mm_set1_ps(kC2), c3 = _mm_set1_ps(kC3),
               c4 = _mm_set1_ps(kC4), c5 = _mm_set1_ps(kC5);
  auto four = [&](const std::int32_t* s) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s));
    __m128i age = _mm_sub_epi32(vref, v);
    age = _mm_and_si128(age, _mm_cmpgt_epi32(age, _mm_setzero_si128()));  // max(age, 0)
    const __m128i never = _mm_cmpeq_epi32(v, vnever);
    const __m128 t = _mm_max_ps(_mm_mul_ps(_mm_cvtepi32_ps(age), vk), vmin);
    const __m128i ni = _mm_cvtps_epi32(t);  // round to nearest
    const __m128 f = _mm_sub_ps(t, _mm_cvtepi32_ps(ni));
    __m128 p = _mm_add_ps(c4, _mm_mul_ps(f, c5));
    p = _mm_add_ps(c3, _mm_mul_ps(f, p));
    p = _mm_add_ps(c2, _mm_mul_ps(f, p));
    p = _mm_add_ps(c1, _mm_mul_ps(f, p));
    p = _mm_add_ps(one, _mm_mul_ps(f, p));
    const __m128 scale = _mm_castsi128_ps(_mm_slli_epi32(_mm_add_epi32(ni, v127), 23));
    const __m128i r = _mm_cvtps_epi32(_mm_mul_ps(_mm_mul_ps(p, scale), v255));
    return _mm_andnot_si128(never, r);
  };
  for (; i + 16 <= n; i += 16) {
    const __m128i a = four(stamps + i), b = four(stamps + i + 4), c = four(stamps + i + 8),
                  d = four(stamps + i + 12);
    const __m128i lo = _mm_packs_epi32(a, b), hi = _mm_packs_epi32(c, d);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm_packus_epi16(lo, hi));
  }
#endif
  for (; i < n; ++i) out[i] = decay_scalar(stamps[i], ref_us, k);
}

TimeSurface::TimeSurface(int width, int height, TimeSurfaceOptions options)
    : width_(width), height_(height), options_(options) {
  if (width <= 0 || height <= 0 || width > 65535 || height > 65535)
    throw InputError("time surface: invalid sensor size " + std::to_string(width) + "x" +
                     std::to_string(height));
  keep_on_ = options_.polarity != PolarityMode::kOff;
  keep_off_ = options_.polarity != PolarityMode::kOn;
  use_off_map_ = options_.polarity == PolarityMode::kSigned;
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  on_.assign(n + kMapPadding, kNever);
  if (use_off_map_) off_.assign(n, kNever);
}

void TimeSurface::rebase(TimeNs t_ns) {
  if (!based_) {
    base_ns_ = t_ns;
    based_ = true;
    return;
  }
  const std::int64_t shift = floor_div(t_ns - base_ns_, 1000);
  base_ns_ += shift * 1000;
  for (auto* map : {&on_, &off_}) {
    for (auto& v : *map) {
      if (v == kNever) continue;
      const std::int64_t nv = static_cast<std::int64_t>(v) - shift;
      v = static_cast<std::int32_t>(std::clamp<std::int64_t>(nv, kNever + 1, kRebaseLimitUs));
    }
  }
}

void TimeSurface::render(TimeNs t_ref_ns, double tau_ms, cv::Mat& out) const {
  if (!(tau_ms > 0.0)) throw InputError("time surface: tau must be positive");
  out.create(height_, width_, CV_8UC1);
  const std::int64_t ref64 = floor_div(t_ref_ns - base_ns_, 1000);
  const auto ref = static_cast<std::int32_t>(
      std::clamp<std::int64_t>(ref64, kNever, (std::int64_t{1} << 30) - 1));
  const auto k = static_cast<float>(-1.0 / (tau_ms * 1000.0));
  if (!use_off_map_) {
    if (out.isContinuous()) {
      render_row_u8(on_.data(), width_ * height_, ref, k, out.ptr<std::uint8_t>());
    } else {
      for (int y = 0; y < height_; ++y)
        render_row_u8(on_.data() + index(0, y), width_, ref, k, out.ptr<std::uint8_t>(y));
    }
    return;
  }
  // Signed: 128 + 127 (e_on - e_off), rendered row by row from the two decayed rows.
  std::vector<std::uint8_t> a(static_cast<std::size_t>(width_)), b(a.size());
  for (int y = 0; y < height_; ++y) {
    render_row_u8(on_.data() + index(0, y), width_, ref, k, a.data());
    render_row_u8(off_.data() + index(0, y), width_, ref, k, b.data());
    auto* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < width_; ++x) {
      const int d = static_cast<int>(a[static_cast<std::size_t>(x)]) -
                    static_cast<int>(b[static_cast<std::size_t>(x)]);
      o[x] = static_cast<std::uint8_t>(128 + (d * 127 + (d >= 0 ? 127 : -127)) / 255);
    }
  }
}

std::optional<TimeNs> TimeSurface::last_timestamp(int x, int y) const {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return std::nullopt;
  std::int32_t v = on_[index(x, y)];
  if (use_off_map_) v = std::max(v, off_[index(x, y)]);
  if (v == kNever) return std::nullopt;
  return base_ns_ + static_cast<TimeNs>(v) * 1000;
}

void TimeSurface::update_merged(std::span<const Event> events) {
  const int width = width_, height = height_;
  std::int32_t* const map = on_.data();
  std::uint64_t recorded = 0, dropped = 0;
  for (const Event& e : events) {
    if (e.x >= width || e.y >= height) {
      ++dropped;
      continue;
    }
    if (!based_) rebase(e.t_ns);
    std::int64_t rel = relative_us(e.t_ns);
    if (rel > kRebaseLimitUs || rel < -kRebaseLimitUs) {
      rebase(e.t_ns);
      rel = relative_us(e.t_ns);
    }
    std::int32_t& v = map[index(e.x, e.y)];
    const auto r = static_cast<std::int32_t>(rel);
    if (r > v) v = r;
    ++recorded;
  }
  events_ += recorded;
  dropped_ += dropped;
}

std::size_t TimeSurface::fired_pixels() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i + kMapPadding < on_.size(); ++i) {
    const bool fired = on_[i] != kNever || (use_off_map_ && off_[i] != kNever);
    n += fired ? 1 : 0;
  }
  return n;
}

namespace {

/// One qualifying pixel of normal_speed: the Sobel components of its stamps (x 8, us/px) and
/// their squared norm.
struct SobelSample {
  std::int64_t norm2, a, b;
};

/// The speed [px/s] normal_speed reports for Sobel components a, b (x 8, us/px).
float sobel_speed(std::int64_t a, std::int64_t b) {
  const double g = std::hypot(static_cast<double>(a) / 8.0, static_cast<double>(b) / 8.0);
  return static_cast<float>(1e6 / g);
}

/// Whether all 9 stamps of the 3x3 block around r1[0] are > threshold.
inline bool all_recent3x3(const std::int32_t* r0, const std::int32_t* r1, const std::int32_t* r2,
                          std::int32_t threshold) {
#if defined(__SSE2__)
  const __m128i t = _mm_set1_epi32(threshold);
  const __m128i a = _mm_cmpgt_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r0 - 1)), t);
  const __m128i b = _mm_cmpgt_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r1 - 1)), t);
  const __m128i c = _mm_cmpgt_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r2 - 1)), t);
  return (_mm_movemask_ps(_mm_castsi128_ps(_mm_and_si128(_mm_and_si128(a, b), c))) & 7) == 7;
#else
  return r0[-1] > threshold && r0[0] > threshold && r0[1] > threshold && r1[-1] > threshold &&
         r1[0] > threshold && r1[1] > threshold && r2[-1] > threshold && r2[0] > threshold &&
         r2[1] > threshold;
#endif
}

}  // namespace

std::optional<TimeSurface::NormalSpeed> TimeSurface::normal_speed(TimeNs t_ref_ns, double window_ms,
                                                                  int step, int min_samples) const {
  if (!based_ || width_ < 3 || height_ < 3) return std::nullopt;
  const std::int64_t ref = relative_us(t_ref_ns);
  const std::int64_t oldest = ref - static_cast<std::int64_t>(window_ms * 1e3);
  // Recent: t != kNever && t >= oldest, i.e. t > threshold (every stamp is >= kNever).
  const auto threshold = static_cast<std::int32_t>(std::clamp<std::int64_t>(
      std::max<std::int64_t>(oldest, std::int64_t{kNever} + 1) - 1,
      std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()));
  thread_local std::vector<SobelSample> samples;
  samples.clear();
  // Sobel components up to 2^24 keep |.|^2 exact and distinct norms more than 2 ulps apart in
  // the square root; beyond (stamps over 4 s apart in one 3x3 block) every speed is computed
  // as it was.
  constexpr std::int64_t kExact = std::int64_t{1} << 24;
  bool exact = true;
  const int w = width_;
  for (int y = 1; y + 1 < height_; y += step) {
    for (int x = 1; x + 1 < w; x += step) {
      const std::int32_t* r0 = &on_[index(x, y - 1)];
      const std::int32_t* r1 = r0 + w;
      const std::int32_t* r2 = r1 + w;
      if (!all_recent3x3(r0, r1, r2, threshold)) continue;
      // Sobel: 8 x the gradient of the stamps [us/px].
      const std::int64_t a = (std::int64_t{r0[1]} - r0[-1]) + 2 * (std::int64_t{r1[1]} - r1[-1]) +
                             (std::int64_t{r2[1]} - r2[-1]);
      const std::int64_t b = (std::int64_t{r2[-1]} - r0[-1]) + 2 * (std::int64_t{r2[0]} - r0[0]) +
                             (std::int64_t{r2[1]} - r0[1]);
      if (a > kExact || a < -kExact || b > kExact || b < -kExact) {
        exact = false;
        // g = |Sobel| / 8 < 1: faster than 1e6 px/s, simultaneous (a flash), not a moving edge.
        if (std::hypot(static_cast<double>(a) / 8.0, static_cast<double>(b) / 8.0) < 1.0) continue;
        samples.push_back({0, a, b});
        continue;
      }
      const std::int64_t norm2 = a * a + b * b;
      if (norm2 < 64) continue;  // g < 1 exactly (as above)
      samples.push_back({norm2, a, b});
    }
  }
  if (static_cast<int>(samples.size()) < min_samples) return std::nullopt;
  const auto n = samples.size();
  const auto k = static_cast<std::ptrdiff_t>(n / 2);  // median rank of the ascending speeds
  const int count = static_cast<int>(n);
  if (!exact) {
    std::vector<float> speeds(n);
    for (std::size_t i = 0; i < n; ++i) speeds[i] = sobel_speed(samples[i].a, samples[i].b);
    std::nth_element(speeds.begin(), speeds.begin() + k, speeds.end());
    return NormalSpeed{static_cast<double>(speeds[static_cast<std::size_t>(k)]), count};
  }
  // Ascending speed is descending |Sobel|^2: the median pixel is the k-th by norm2, descending.
  // Pixels with a larger norm2 have speeds <= the median block's, smaller ones >= it; within
  // the pixels of the median's norm2 the float speeds may differ by an ulp of hypot, so they
  // are computed and ordered.
  std::nth_element(samples.begin(), samples.begin() + k, samples.end(),
                   [](const SobelSample& p, const SobelSample& q) { return p.norm2 > q.norm2; });
  const std::int64_t median_norm2 = samples[static_cast<std::size_t>(k)].norm2;
  std::ptrdiff_t larger = 0;
  thread_local std::vector<float> ties;
  ties.clear();
  for (const SobelSample& p : samples) {
    if (p.norm2 > median_norm2) {
      ++larger;
    } else if (p.norm2 == median_norm2) {
      ties.push_back(sobel_speed(p.a, p.b));
    }
  }
  const auto pos = k - larger;  // 0 <= pos < ties.size()
  std::nth_element(ties.begin(), ties.begin() + pos, ties.end());
  return NormalSpeed{static_cast<double>(ties[static_cast<std::size_t>(pos)]), count};
}

std::optional<std::pair<TimeSurface::NormalSpeed, double>> TimeSurface::normal_speed_widening(
    TimeNs t_ref_ns, double window_ms, double max_window_ms, int step, int min_samples) const {
  for (double w = window_ms;; w *= 2.0) {
    if (auto v = normal_speed(t_ref_ns, w, step, min_samples)) return std::make_pair(*v, w);
    if (2.0 * w > max_window_ms) return std::nullopt;
  }
}

void TimeSurface::clear() {
  std::fill(on_.begin(), on_.end(), kNever);
  std::fill(off_.begin(), off_.end(), kNever);
  events_ = 0;
  dropped_ = 0;
  based_ = false;
  base_ns_ = 0;
}

Undistorter::Undistorter(const CameraModel& camera) {
  const int w = camera.width(), h = camera.height();
  cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3d ray((u - camera.cx()) / camera.fx(), (v - camera.cy()) / camera.fy(),
                                1.0);
      Eigen::Vector2d uv;
      if (!camera.project(ray, uv)) uv.setConstant(-1.0);
      mx.at<float>(v, u) = static_cast<float>(uv.x());
      my.at<float>(v, u) = static_cast<float>(uv.y());
    }
  }
  cv::convertMaps(mx, my, map1_, map2_, CV_16SC2);
}

void Undistorter::apply(const cv::Mat& in, cv::Mat& out) const {
  cv::remap(in, out, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
}

}  // namespace aquaev::representation
