#include "aquaev/representation/ts_metric.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "aquaev/core/error.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace aquaev::representation {

namespace {

std::vector<float> gaussian_kernel(double sigma, int radius) {
  std::vector<float> k(static_cast<std::size_t>(2 * radius + 1));
  double sum = 0.0;
  for (int i = -radius; i <= radius; ++i) {
    const double v = std::exp(-0.5 * i * i / (sigma * sigma));
    k[static_cast<std::size_t>(i + radius)] = static_cast<float>(v);
    sum += v;
  }
  for (auto& v : k) v = static_cast<float>(v / sum);
  return k;
}

/// Radius of the box whose variance ((2r+1)^2 - 1) / 12 is closest to rho^2.
int box_radius(double rho) {
  const double r = (std::sqrt(12.0 * rho * rho + 1.0) - 1.0) / 2.0;
  return std::max(1, static_cast<int>(std::lround(r)));
}

/// out[x] = sum_t k[t] * in[x + t] for x in [0, n): in has n + taps - 1 valid entries.
__attribute__((always_inline)) inline void convolve_row(const float* __restrict in,
                                                        const float* __restrict k, int taps, int n,
                                                        float* __restrict out) {
#pragma GCC ivdep
  for (int x = 0; x < n; ++x) out[x] = k[0] * in[x];
  for (int t = 1; t < taps; ++t) {
    const float kt = k[t];
    const float* __restrict src = in + t;
#pragma GCC ivdep
    for (int x = 0; x < n; ++x) out[x] += kt * src[x];
  }
}

/// out[x] = sum_t k[t] * rows[t][x] (a vertical filter over row pointers).
__attribute__((always_inline)) inline void combine_rows(const float* const* rows,
                                                        const float* __restrict k, int taps,
                                                        std::size_t n, float* __restrict out) {
  const float* __restrict first = rows[0];
#pragma GCC ivdep
  for (std::size_t x = 0; x < n; ++x) out[x] = k[0] * first[x];
  for (int t = 1; t < taps; ++t) {
    const float kt = k[t];
    const float* __restrict src = rows[t];
#pragma GCC ivdep
    for (std::size_t x = 0; x < n; ++x) out[x] += kt * src[x];
  }
}

/// Replicates the ends of a row held at pad + r (length n) into the r cells either side.
__attribute__((always_inline)) inline void pad_row(float* pad, int n, int r) {
  for (int i = 0; i < r; ++i) {
    pad[i] = pad[r];
    pad[r + n + i] = pad[r + n - 1];
  }
}

}  // namespace

TsMetric::TsMetric(MetricOptions options) : options_(options) {
  if (!(options_.rho > options_.sigma_g))
    throw ConfigError("metric.rho: must be greater than sigma_g (Eq. 2)");
  if (options_.downscale != 1 && options_.downscale != 2)
    throw ConfigError("metric.downscale: must be 1 or 2");
  const double scale = options_.downscale;
  const double sg = options_.sigma_g / scale, rho = options_.rho / scale;
  rs_ = std::max(1, static_cast<int>(std::ceil(2.5 * sg)));
  smooth_k_ = gaussian_kernel(sg, rs_);
  if (options_.integration == Integration::kBox) {
    ri_ = box_radius(rho);
    integ_k_.assign(static_cast<std::size_t>(2 * ri_ + 1), 1.0f);  // C is scale-invariant
  } else {
    ri_ = std::max(1, static_cast<int>(std::ceil(2.5 * rho)));
    integ_k_ = gaussian_kernel(rho, ri_);
  }
}

void TsMetric::prepare(int w, int h) {
  if (w == w_ && h == h_) return;
  w_ = w;
  h_ = h;
  const auto W = static_cast<std::size_t>(w);
  const int rp = 2 * ri_ + 1;
  s_ring_.assign(3 * W, 0.0f);
  p_ring_.assign(static_cast<std::size_t>(rp) * 4 * W, 0.0f);  // Juu0, Juv0, Jvv0, G per slot
  pad_.assign(W + 2 * static_cast<std::size_t>(std::max(rs_, ri_)) + 2, 0.0f);
  vsum_.assign(3 * (W + 2 * static_cast<std::size_t>(ri_)), 0.0f);
  hrow_.assign(3 * W, 0.0f);
  cols_.assign(5 * W, 0.0f);
}

MetricResult TsMetric::evaluate(const cv::Mat& ts, bool with_entropy) {
  if (ts.type() != CV_8UC1 || ts.empty())
    throw InputError("metric: expected a non-empty 8-bit single-channel time surface");
  MetricResult r;
  if (options_.downscale == 1) {
    small_.resize(ts.total());
    for (int y = 0; y < ts.rows; ++y) {
      const auto* p = ts.ptr<std::uint8_t>(y);
      float* o = small_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(ts.cols);
      for (int x = 0; x < ts.cols; ++x) o[x] = static_cast<float>(p[x]);
    }
    prepare(ts.cols, ts.rows);
    r = run_float(ts.cols, ts.rows);
  } else {
    const int w = ts.cols / 2, h = ts.rows / 2;
    if (w < 2 || h < 2) throw InputError("metric: image too small for downscale 2");
    small_.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    for (int y = 0; y < h; ++y) {
      const auto* a = ts.ptr<std::uint8_t>(2 * y);
      const auto* b = ts.ptr<std::uint8_t>(2 * y + 1);
      float* o = small_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
      for (int x = 0; x < w; ++x)
        o[x] = 0.25f * (static_cast<float>(a[2 * x]) + static_cast<float>(a[2 * x + 1]) +
                        static_cast<float>(b[2 * x]) + static_cast<float>(b[2 * x + 1]));
    }
    prepare(w, h);
    r = run_float(w, h);
  }
  if (with_entropy) r.entropy_bits = histogram_entropy(ts);
  return r;
}

#define AQUAEV_INLINE __attribute__((always_inline))
constexpr int kMaxTaps = 64;  // sigma, rho <= 10 px => at most 2 ceil(2.5 * 10) + 1 = 51 taps

namespace {

/// Scratch and parameters of one kernel call.
struct KernelArgs {
  const float* img;
  int w, h;
  const float* ks;
  int rs;
  const float* ki;
  int ri;
  float eta, eps;
  float *s_ring, *p_ring, *pad, *vsum, *hrow, *cols;
};
struct KernelSums {
  double sum_q = 0, energy = 0, sum_g = 0, sum_c = 0;
  std::size_t valid = 0;
};

/// Stage 4 on one row: closed-form coherence (Eq. 4), Q = C G (Eq. 5), masked column sums (Eq. 6).
#define AQUAEV_FINAL_ROW_ARGS                                                                      \
  const float *__restrict in, const float *__restrict huu, const float *__restrict huv,            \
      const float *__restrict hvv, const float *__restrict g, std::size_t W, float eta, float eps, \
      float *__restrict aq, float *__restrict ai, float *__restrict ag, float *__restrict ac,      \
      float *__restrict an
AQUAEV_INLINE inline void final_row_tail(std::size_t x, AQUAEV_FINAL_ROW_ARGS);

#if defined(__x86_64__)
__attribute__((target("avx2,fma"))) void final_row_avx2(AQUAEV_FINAL_ROW_ARGS) {
  std::size_t x = 0;
  {
    const __m256 veta = _mm256_set1_ps(eta), veps = _mm256_set1_ps(eps),
                 veps2 = _mm256_set1_ps(eps * eps), one = _mm256_set1_ps(1.0f),
                 four = _mm256_set1_ps(4.0f);
    for (; x + 8 <= W; x += 8) {
      const __m256 i = _mm256_loadu_ps(in + x);
      const __m256 m = _mm256_and_ps(_mm256_cmp_ps(i, veta, _CMP_GT_OQ), one);
      const __m256 uu = _mm256_loadu_ps(huu + x), uv = _mm256_loadu_ps(huv + x),
                   vv = _mm256_loadu_ps(hvv + x), gg = _mm256_loadu_ps(g + x);
      const __m256 tr = _mm256_add_ps(uu, vv), d = _mm256_sub_ps(uu, vv);
      const __m256 num = _mm256_fmadd_ps(d, d, _mm256_mul_ps(four, _mm256_mul_ps(uv, uv)));
      const __m256 den = _mm256_max_ps(_mm256_mul_ps(tr, tr), veps2);
      const __m256 coh =
          _mm256_and_ps(_mm256_div_ps(num, den), _mm256_cmp_ps(tr, veps, _CMP_GT_OQ));
      const __m256 mc = _mm256_mul_ps(m, coh);
      _mm256_storeu_ps(aq + x, _mm256_fmadd_ps(mc, gg, _mm256_loadu_ps(aq + x)));
      _mm256_storeu_ps(ai + x, _mm256_fmadd_ps(m, i, _mm256_loadu_ps(ai + x)));
      _mm256_storeu_ps(ag + x, _mm256_fmadd_ps(m, gg, _mm256_loadu_ps(ag + x)));
      _mm256_storeu_ps(ac + x, _mm256_add_ps(mc, _mm256_loadu_ps(ac + x)));
      _mm256_storeu_ps(an + x, _mm256_add_ps(m, _mm256_loadu_ps(an + x)));
    }
  }
  final_row_tail(x, in, huu, huv, hvv, g, W, eta, eps, aq, ai, ag, ac, an);
}
#endif

AQUAEV_INLINE inline void final_row_tail(std::size_t x, AQUAEV_FINAL_ROW_ARGS) {
  for (; x < W; ++x) {
    const float i = in[x];
    const float m = i > eta ? 1.0f : 0.0f;
    const float tr = huu[x] + hvv[x];
    const float d = huu[x] - hvv[x];
    const float num = d * d + 4.0f * huv[x] * huv[x];
    const float den = std::max(tr * tr, eps * eps);
    const float coh = tr > eps ? num / den : 0.0f;
    aq[x] += m * coh * g[x];
    ai[x] += m * i;
    ag[x] += m * g[x];
    ac[x] += m * coh;
    an[x] += m;
  }
}

template <bool kAvx2>
AQUAEV_INLINE inline void final_row_impl(const float* __restrict in, const float* __restrict huu,
                                         const float* __restrict huv, const float* __restrict hvv,
                                         const float* __restrict g, std::size_t W, float eta,
                                         float eps, float* __restrict aq, float* __restrict ai,
                                         float* __restrict ag, float* __restrict ac,
                                         float* __restrict an) {
#if defined(__x86_64__)
  if constexpr (kAvx2) {
    final_row_avx2(in, huu, huv, hvv, g, W, eta, eps, aq, ai, ag, ac, an);
    return;
  }
#endif
  final_row_tail(0, in, huu, huv, hvv, g, W, eta, eps, aq, ai, ag, ac, an);
}

/// The fused streaming pass (see TsMetric); compiled twice (baseline and AVX2) by the wrappers.
template <bool kAvx2>
AQUAEV_INLINE inline KernelSums metric_kernel(const KernelArgs& a) {
  auto final_row = [](auto... args) AQUAEV_INLINE { final_row_impl<kAvx2>(args...); };
  using Pixel = float;
  const int w = a.w, h = a.h;
  const std::size_t stride = static_cast<std::size_t>(w);
  const Pixel* img = a.img;
  const auto W = static_cast<std::size_t>(w);
  const int rs = a.rs, ri = a.ri, rp = 2 * a.ri + 1;
  const int ts = 2 * rs + 1, ti = 2 * ri + 1;
  const float* ks = a.ks;
  const float* ki = a.ki;
  const float eta = a.eta;
  const float eps = a.eps;
  auto row_of = [&](int y) AQUAEV_INLINE { return img + static_cast<std::size_t>(y) * stride; };
  auto s_row = [&](int y) AQUAEV_INLINE { return a.s_ring + static_cast<std::size_t>(y % 3) * W; };
  auto p_row = [&](int y, int c) AQUAEV_INLINE {
    return a.p_ring + (static_cast<std::size_t>(y % rp) * 4 + static_cast<std::size_t>(c)) * W;
  };

  // Stage 1: S = G_sigma * I (vertical then horizontal, replicated borders).
  auto produce_s = [&](int y) AQUAEV_INLINE {
    float* pad = a.pad;
    float* acc = pad + rs;
    const float* rows[kMaxTaps] = {};
    for (int t = 0; t < ts; ++t) rows[t] = row_of(std::clamp(y + t - rs, 0, h - 1));
    combine_rows(rows, ks, ts, W, acc);
    pad_row(pad, w, rs);
    convolve_row(pad, ks, ts, w, s_row(y));
  };
  // Stage 2: gradient by central differences, tensor products and G = |grad I| (Eqs. 2, 5).
  auto produce_p = [&](int y) AQUAEV_INLINE {
    const float* ra = s_row(std::max(y - 1, 0));
    const float* b = s_row(y);
    const float* c = s_row(std::min(y + 1, h - 1));
    float* __restrict juu = p_row(y, 0);
    float* __restrict juv = p_row(y, 1);
    float* __restrict jvv = p_row(y, 2);
    float* __restrict g = p_row(y, 3);
    auto store = [&](std::size_t x, float gx) AQUAEV_INLINE {
      const float gy = 0.5f * (c[x] - ra[x]);
      juu[x] = gx * gx;
      juv[x] = gx * gy;
      jvv[x] = gy * gy;
      g[x] = std::sqrt(gx * gx + gy * gy);
    };
    store(0, b[1] - b[0]);  // one-sided at the borders
    store(W - 1, b[W - 1] - b[W - 2]);
#pragma GCC ivdep
    for (std::size_t x = 1; x < W - 1; ++x) {
      const float gx = 0.5f * (b[x + 1] - b[x - 1]);
      const float gy = 0.5f * (c[x] - ra[x]);
      juu[x] = gx * gx;
      juv[x] = gx * gy;
      jvv[x] = gy * gy;
      g[x] = std::sqrt(gx * gx + gy * gy);
    }
  };

  double sum_q = 0.0, energy = 0.0, sum_g = 0.0, sum_c = 0.0;
  std::size_t valid = 0;
  int next_s = 0, next_p = 0;
  const std::size_t vw = W + 2 * static_cast<std::size_t>(ri);
  for (int o = 0; o < h; ++o) {
    const int target = std::min(o + ri, h - 1);
    while (next_p <= target) {
      const int need_s = std::min(next_p + 1, h - 1);
      while (next_s <= need_s) produce_s(next_s++);
      produce_p(next_p++);
    }
    // Stage 3: J_rho = G_rho * (grad grad^T), separable (Eq. 2).
    for (int c = 0; c < 3; ++c) {
      float* v = a.vsum + static_cast<std::size_t>(c) * vw;
      float* acc = v + ri;
      const float* rows[kMaxTaps] = {};
      for (int t = 0; t < ti; ++t) rows[t] = p_row(std::clamp(o + t - ri, 0, h - 1), c);
      combine_rows(rows, ki, ti, W, acc);
      pad_row(v, w, ri);
      convolve_row(v, ki, ti, w, a.hrow + static_cast<std::size_t>(c) * W);
    }
    // Stage 4: coherence in closed form (Eq. 4), Q = C G (Eq. 5), masked sums over R (Eq. 6).
    const float* __restrict huu = a.hrow;
    const float* __restrict huv = a.hrow + W;
    const float* __restrict hvv = a.hrow + 2 * W;
    const float* __restrict g = p_row(o, 3);
    const Pixel* __restrict in = row_of(o);
    // Column accumulators (elementwise, so they vectorise without reassociating a reduction).
    float* __restrict aq = a.cols;
    float* __restrict ai = a.cols + W;
    float* __restrict ag = a.cols + 2 * W;
    float* __restrict ac = a.cols + 3 * W;
    float* __restrict an = a.cols + 4 * W;
    final_row(in, huu, huv, hvv, g, W, eta, eps, aq, ai, ag, ac, an);
  }
  for (std::size_t x = 0; x < W; ++x) {
    sum_q += a.cols[x];
    energy += a.cols[W + x];
    sum_g += a.cols[2 * W + x];
    sum_c += a.cols[3 * W + x];
    valid += static_cast<std::size_t>(a.cols[4 * W + x]);
  }
  return KernelSums{sum_q, energy, sum_g, sum_c, valid};
}

KernelSums metric_kernel_default(const KernelArgs& a) { return metric_kernel<false>(a); }
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define AQUAEV_HAVE_AVX2_PATH 1
__attribute__((target("avx2,fma"))) KernelSums metric_kernel_avx2(const KernelArgs& a) {
  return metric_kernel<true>(a);
}
#endif

}  // namespace

MetricResult TsMetric::run_float(int w, int h) {
  KernelArgs a{small_.data(),
               w,
               h,
               smooth_k_.data(),
               rs_,
               integ_k_.data(),
               ri_,
               static_cast<float>(options_.eta),
               static_cast<float>(options_.trace_epsilon),
               s_ring_.data(),
               p_ring_.data(),
               pad_.data(),
               vsum_.data(),
               hrow_.data(),
               cols_.data()};
  std::fill(cols_.begin(), cols_.end(), 0.0f);
  KernelSums k;
#if defined(AQUAEV_HAVE_AVX2_PATH)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    k = metric_kernel_avx2(a);
  } else {
    k = metric_kernel_default(a);
  }
#else
  k = metric_kernel_default(a);
#endif
  MetricResult r;
  r.sum_q = k.sum_q;
  r.energy = k.energy;
  r.valid_pixels = k.valid;
  if (k.valid > 0) {
    r.m = k.energy > 0.0 ? k.sum_q / k.energy : 0.0;
    r.mean_gradient = k.sum_g / static_cast<double>(k.valid);
    r.mean_coherence = k.sum_c / static_cast<double>(k.valid);
  }
  return r;
}

double coherence_closed_form(double juu, double juv, double jvv, double eps) {
  const double tr = juu + jvv;
  if (tr < eps) return 0.0;
  const double d = juu - jvv;
  return (d * d + 4.0 * juv * juv) / (tr * tr);
}

double coherence_from_eigenvalues(double juu, double juv, double jvv, double eps) {
  const double tr = juu + jvv;
  if (tr < eps) return 0.0;
  const double disc = std::sqrt(std::max(0.0, 0.25 * (juu - jvv) * (juu - jvv) + juv * juv));
  const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
  const double c = (l1 - l2) / (l1 + l2);
  return c * c;
}

double histogram_entropy(const cv::Mat& img) {
  std::array<std::uint32_t, 256> hist{};
  for (int y = 0; y < img.rows; ++y) {
    const auto* p = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < img.cols; ++x) ++hist[p[x]];
  }
  const double n = static_cast<double>(img.total());
  double e = 0.0;
  for (auto c : hist) {
    if (c == 0) continue;
    const double p = c / n;
    e -= p * std::log2(p);
  }
  return e;
}

MetricResult evaluate_metric_reference(const cv::Mat& ts, const MetricOptions& options,
                                       bool with_entropy) {
  if (ts.type() != CV_8UC1 || ts.empty())
    throw InputError("metric: expected a non-empty 8-bit single-channel time surface");
  cv::Mat src;
  ts.convertTo(src, CV_64F);
  if (options.downscale == 2) {
    cv::Mat half(src.rows / 2, src.cols / 2, CV_64F);
    for (int y = 0; y < half.rows; ++y)
      for (int x = 0; x < half.cols; ++x)
        half.at<double>(y, x) =
            0.25 * (src.at<double>(2 * y, 2 * x) + src.at<double>(2 * y, 2 * x + 1) +
                    src.at<double>(2 * y + 1, 2 * x) + src.at<double>(2 * y + 1, 2 * x + 1));
    src = half;
  }
  const double scale = options.downscale;
  cv::Mat s;
  cv::GaussianBlur(src, s, cv::Size(0, 0), options.sigma_g / scale, 0.0, cv::BORDER_REPLICATE);
  cv::Mat gx(s.size(), CV_64F), gy(s.size(), CV_64F);
  for (int y = 0; y < s.rows; ++y) {
    for (int x = 0; x < s.cols; ++x) {
      const int xl = std::max(x - 1, 0), xr = std::min(x + 1, s.cols - 1);
      const int yu = std::max(y - 1, 0), yd = std::min(y + 1, s.rows - 1);
      gx.at<double>(y, x) = 0.5 * (s.at<double>(y, xr) - s.at<double>(y, xl));
      gy.at<double>(y, x) = 0.5 * (s.at<double>(yd, x) - s.at<double>(yu, x));
    }
  }
  cv::Mat juu = gx.mul(gx), juv = gx.mul(gy), jvv = gy.mul(gy);
  const double rho = options.rho / scale;
  for (cv::Mat* m : {&juu, &juv, &jvv})
    cv::GaussianBlur(*m, *m, cv::Size(0, 0), rho, 0.0, cv::BORDER_REPLICATE);
  MetricResult r;
  double sum_g = 0.0, sum_c = 0.0;
  for (int y = 0; y < src.rows; ++y) {
    for (int x = 0; x < src.cols; ++x) {
      const double i = src.at<double>(y, x);
      if (!(i > options.eta)) continue;
      const double g = std::hypot(gx.at<double>(y, x), gy.at<double>(y, x));
      const double c = coherence_from_eigenvalues(juu.at<double>(y, x), juv.at<double>(y, x),
                                                  jvv.at<double>(y, x), options.trace_epsilon);
      r.sum_q += c * g;
      r.energy += i;
      sum_g += g;
      sum_c += c;
      ++r.valid_pixels;
    }
  }
  if (r.valid_pixels > 0) {
    r.m = r.energy > 0.0 ? r.sum_q / r.energy : 0.0;
    r.mean_gradient = sum_g / static_cast<double>(r.valid_pixels);
    r.mean_coherence = sum_c / static_cast<double>(r.valid_pixels);
  }
  if (with_entropy) r.entropy_bits = histogram_entropy(ts);
  return r;
}

}  // namespace aquaev::representation
