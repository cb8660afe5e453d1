#pragma once
/// \file The structure-aware information metric M(tau) of a time surface (Eqs. 2-6) and the image
/// statistics the paper compares it with (Fig. 2: entropy, mean gradient, mean coherence).

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "aquaev/representation/options.hpp"

namespace aquaev::representation {

/// M(tau) and its parts for one time-surface image.
struct MetricResult {
  double m = 0.0;                ///< Eq. 6: sum_R Q / sum_R I (0 when R is empty)
  double sum_q = 0.0;            ///< sum over R of Q = C * G (Eq. 5)
  double energy = 0.0;           ///< sum over R of I (valid energy)
  std::size_t valid_pixels = 0;  ///< |R|, R = {I > eta}
  double mean_gradient = 0.0;    ///< mean over R of G = |grad I|
  double mean_coherence = 0.0;   ///< mean over R of C (Eq. 4)
  double entropy_bits = 0.0;     ///< Shannon entropy of the 8-bit histogram of the whole TS
};

/// Evaluates M(tau) on 8-bit time surfaces. Holds its scratch buffers, so one instance per thread;
/// evaluate() does not allocate after the first call at a given size.
///
/// Fast path: one streaming pass over the rows with ring buffers (working set in L1/L2):
/// Gaussian pre-smoothing at sigma_g (separable, radius ceil(2.5 sigma)), central differences,
/// products, separable integration at rho (box of the same variance, or sampled Gaussian), closed
/// form coherence ((Juu - Jvv)^2 + 4 Juv^2) / (Juu + Jvv)^2 (Eq. 4 without eigenvalues), and masked
/// sums over R. Borders replicate.
class TsMetric {
 public:
  explicit TsMetric(MetricOptions options = {});

  /// M(tau) of ts (CV_8UC1). with_entropy adds the 256-bin histogram entropy.
  MetricResult evaluate(const cv::Mat& ts, bool with_entropy = false);

  [[nodiscard]] const MetricOptions& options() const { return options_; }

 private:
  MetricResult run_float(int w, int h);  // on small_ (w x h floats)
  void prepare(int w, int h);

  MetricOptions options_;
  std::vector<float> smooth_k_, integ_k_;
  int rs_ = 0, ri_ = 0;
  int w_ = -1, h_ = -1;
  // Scratch: ring buffers and padded rows.
  std::vector<float> small_, s_ring_, p_ring_, pad_, vsum_, hrow_, cols_;
};

/// The same quantities with the textbook operations: OpenCV Gaussian filters (radius 4 sigma) in
/// double precision and the eigenvalues of each 2x2 tensor (Eq. 3 -> Eq. 4). Slow; the reference
/// the fast path is checked against.
MetricResult evaluate_metric_reference(const cv::Mat& ts, const MetricOptions& options,
                                       bool with_entropy = false);

/// Coherence of a 2x2 structure tensor from its eigenvalues (Eq. 4); 0 when the trace is below
/// eps.
double coherence_from_eigenvalues(double juu, double juv, double jvv, double eps = 1e-12);
/// Coherence in closed form ((Juu - Jvv)^2 + 4 Juv^2) / (Juu + Jvv)^2; 0 when the trace < eps.
double coherence_closed_form(double juu, double juv, double jvv, double eps = 1e-12);

/// Shannon entropy [bits] of the 8-bit histogram of img (CV_8UC1).
double histogram_entropy(const cv::Mat& img);

}  // namespace aquaev::representation
