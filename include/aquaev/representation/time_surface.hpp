#pragma once
/// \file The time surface of one camera: a last-timestamp map updated by every event and rendered
/// at a reference time with a decay tau into an 8-bit image (Eq. 1).

#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/types.hpp"
#include "aquaev/representation/options.hpp"

namespace aquaev::representation {

/// Last-timestamp map of one camera and its Eq. 1 rendering.
///
/// Storage: one int32 per pixel holding the event time in microseconds relative to an internal
/// base time (re-based automatically, so any stream length works); half the memory traffic of
/// int64 nanoseconds and converted to float by one SIMD instruction. Stamps are therefore
/// quantised to 1 us (floor), which changes I by at most 255 * 1us / tau (< 0.26 LSB for
/// tau >= 1 ms). Pixels that never fired render as 0. A pixel keeps the newest stamp it has seen,
/// so out-of-order events cannot move it back in time. Events newer than t_ref render as 255
/// (their age is clamped to 0).
class TimeSurface {
 public:
  TimeSurface(int width, int height, TimeSurfaceOptions options = {});

  /// Records one event (ignored and counted when outside the sensor).
  void update(const Event& e) {
    if (e.x >= width_ || e.y >= height_) {
      ++dropped_;
      return;
    }
    if (e.polarity ? !keep_on_ : !keep_off_) return;
    if (!based_) rebase(e.t_ns);
    std::int64_t rel = relative_us(e.t_ns);
    if (rel > kRebaseLimitUs || rel < -kRebaseLimitUs) {
      rebase(e.t_ns);
      rel = relative_us(e.t_ns);
    }
    std::int32_t& v = (use_off_map_ && !e.polarity ? off_ : on_)[index(e.x, e.y)];
    const auto r = static_cast<std::int32_t>(rel);
    if (r > v) v = r;
    ++events_;
  }
  /// Records a time-ordered (or nearly ordered) batch of events (the same as one update(e)
  /// per event).
  void update(std::span<const Event> events) {
    if (use_off_map_ || !keep_on_ || !keep_off_) {
      for (const Event& e : events) update(e);
      return;
    }
    update_merged(events);
  }

  /// Renders Eq. 1 at t_ref with decay tau_ms into out (CV_8UC1, reallocated only when the size
  /// differs). Thread-safe for concurrent const use.
  void render(TimeNs t_ref_ns, double tau_ms, cv::Mat& out) const;
  /// Same, returning a new image.
  [[nodiscard]] cv::Mat render(TimeNs t_ref_ns, double tau_ms) const {
    cv::Mat out;
    render(t_ref_ns, tau_ms, out);
    return out;
  }

  /// Newest stamp recorded at a pixel (1 us resolution), or nullopt when it never fired.
  /// For kSigned the newer of the ON and OFF stamps.
  [[nodiscard]] std::optional<TimeNs> last_timestamp(int x, int y) const;
  /// Pixels that have fired at least once.
  [[nodiscard]] std::size_t fired_pixels() const;

  /// Median normal speed of the moving edges [px/s] from the last-timestamp map alone (no tau):
  /// at a pixel whose 8 neighbours all fired within window_ms before t_ref, the plane through
  /// their stamps (Sobel) has slope |grad t| = 1 / v_n. Every step-th pixel in x and y is
  /// examined; isolated (noise) events never qualify. Nothing when fewer than min_samples pixels
  /// qualify (no motion, or none measurable within the window).
  struct NormalSpeed {
    double median_px_s = 0.0;
    int samples = 0;
  };
  /// The median is selected on the exact integer |Sobel|^2 of each pixel and std::hypot is
  /// evaluated only for the pixels that share the median's (ties), which gives the same result
  /// as taking the median of every pixel's float speed (hypot is monotonic to within 1 ulp,
  /// and distinct integers below 2^49 are more than 2 ulps apart in the square root); pixels
  /// whose Sobel components exceed 2^24 (stamps over 4 s apart in one 3x3 block) take the
  /// full path.
  /// Reuses a per-thread scratch buffer (no allocation per call).
  [[nodiscard]] std::optional<NormalSpeed> normal_speed(TimeNs t_ref_ns, double window_ms,
                                                        int step = 2, int min_samples = 50) const;
  /// normal_speed over window_ms and, while too few pixels qualify, over twice, four times ...
  /// the window up to max_window_ms (inclusive): on a sparse surface (dim or turbid water, weak
  /// texture) few 3x3 blocks fill within a short window, and a lagged speed is better than
  /// none. The second member is the window that gave the speed [ms].
  [[nodiscard]] std::optional<std::pair<NormalSpeed, double>> normal_speed_widening(
      TimeNs t_ref_ns, double window_ms, double max_window_ms, int step = 2,
      int min_samples = 50) const;
  /// Forgets every event.
  void clear();

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] const TimeSurfaceOptions& options() const { return options_; }
  [[nodiscard]] std::uint64_t events() const { return events_; }
  [[nodiscard]] std::uint64_t dropped_out_of_bounds() const { return dropped_; }

 private:
  static constexpr std::int32_t kNever = -(1 << 30);         // never-fired sentinel
  static constexpr std::int64_t kRebaseLimitUs = 1LL << 29;  // ~9 min before a re-base
  [[nodiscard]] std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(x);
  }
  void rebase(TimeNs t_ns);
  /// update(events) for one map that keeps both polarities (kMerged), members held in locals.
  void update_merged(std::span<const Event> events);
  /// floor((t - base) / 1 us)
  [[nodiscard]] std::int64_t relative_us(TimeNs t_ns) const {
    const std::int64_t d = t_ns - base_ns_;
    return d >= 0 ? d / 1000 : -((999 - d) / 1000);
  }

  int width_ = 0, height_ = 0;
  TimeSurfaceOptions options_;
  bool keep_on_ = true, keep_off_ = true, use_off_map_ = false;
  TimeNs base_ns_ = 0;
  bool based_ = false;
  // merged / ON / OFF-only map, then kMapPadding cells of kNever (normal_speed's 16-byte loads
  // of the last row read past its end)
  static constexpr std::size_t kMapPadding = 4;
  std::vector<std::int32_t> on_;
  std::vector<std::int32_t> off_;  // OFF map in kSigned mode
  std::uint64_t events_ = 0, dropped_ = 0;
};

/// Renders the decayed values 255 exp(-age/tau) of one int32 stamp row (SSE2 when available).
/// age = ref - stamp in microseconds; exposed for tests.
void render_row_u8(const std::int32_t* stamps, int n, std::int32_t ref_us, float neg_inv_tau_us,
                   std::uint8_t* out);

/// Precomputed remap from a distorted camera to the ideal pinhole with the same K
/// (CameraModel::project of each target pixel's ray), applied with bilinear interpolation.
class Undistorter {
 public:
  explicit Undistorter(const CameraModel& camera);
  /// out(u, v) = in(distorted pixel of (u, v)); pixels mapping outside are 0.
  void apply(const cv::Mat& in, cv::Mat& out) const;

 private:
  cv::Mat map1_, map2_;  // fixed-point maps (cv::convertMaps)
};

}  // namespace aquaev::representation
