#pragma once
/// \file Event denoising before the time surface (docs/denoising.md): a spatio-temporal
/// background-activity (BA) filter and online hot-pixel masking, one EventFilter per camera.
///
/// BA filter: an event is kept when one of its neighbours (not the pixel itself) fired within the
/// support window T before it. Uncorrelated background activity at r events/s per pixel finds
/// such support with probability p = 1 - exp(-n r T) (n neighbours; r / 2 when the support must
/// have the same polarity); moving edges almost always do. With `adaptive`, T is the longest window
/// (up to window_ms) for which p stays below max_noise_pass at the estimated noise rate, so quiet
/// sensors keep more of a slow edge and noisy ones reject more noise. With a known image speed T is
/// also at most the time the image needs to move motion_px.
///
/// Every period_s the per-pixel event counts of the period are evaluated:
/// - noise rate: among pixels whose 8 neighbours stayed silent, P(one event) / P(none) = r T for
///   Poisson noise, while signal seldom fires a pixel alone; averaged over noise_time_constant_s;
/// - hot pixels: a pixel far above the third-busiest of its 8 neighbours (ratio) and above an
///   absolute floor (min_rate_hz) is masked. Masked pixels keep being counted: one stays masked
///   while it fires at min_rate_hz and is released at the first evaluation where it does not. A
///   busy edge is busy in its neighbours too and is not masked.

#include <cstdint>
#include <span>
#include <vector>

#include "aquaev/core/types.hpp"
#include "aquaev/representation/options.hpp"

namespace aquaev::representation {

/// Counts of one EventFilter::filter call.
struct FilterStats {
  std::uint64_t events_in = 0;
  std::uint64_t kept = 0;
  std::uint64_t rejected_background = 0;  ///< no neighbour support within the window
  std::uint64_t rejected_hot = 0;         ///< from a masked (hot) pixel
  std::uint64_t out_of_bounds = 0;        ///< outside the sensor (dropped, counted)
};

/// The filter's estimates after the last call.
struct FilterState {
  double noise_rate_hz = 0.0;  ///< estimated background activity per pixel [events/s]
  double window_ms = 0.0;      ///< support window in use
  /// Of the background activity, what still gets through: noise_rate_hz times the chance that
  /// a noise event finds support, 1 - exp(-n r T) (the rate itself when the BA filter is off).
  double residual_noise_hz = 0.0;
  int masked_pixels = 0;  ///< pixels masked as hot
};

/// Background-activity filter and hot-pixel mask of one camera. Events must come in (nearly)
/// increasing time order, as readers deliver them; slightly older events count as supported.
class EventFilter {
 public:
  EventFilter(int width, int height, DenoiseOptions options = {});

  /// Appends the kept events of `in` to `out` (in order). With options.enabled false every
  /// in-bounds event is kept.
  FilterStats filter(std::span<const Event> in, EventArray& out);

  [[nodiscard]] const FilterState& state() const { return state_; }
  [[nodiscard]] const DenoiseOptions& options() const { return opt_; }
  /// Whether pixel (x, y) is masked as hot now.
  [[nodiscard]] bool masked(int x, int y) const {
    return hot_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                static_cast<std::size_t>(x)] != 0;
  }
  /// Forgets all history (support map, counts, mask, noise estimate).
  void reset();
  /// The image speed the support window may follow (background.motion_px); < 0 = unknown.
  void set_image_speed(double px_per_s) { image_speed_px_s_ = px_per_s; }

 private:
  /// Every hot_pixels.period_s: the hot-pixel mask and the noise estimate from the counts.
  void evaluate_period(TimeNs t_ns);
  void mask_hot_pixels(double elapsed_s);
  void estimate_noise(double elapsed_s);
  [[nodiscard]] TimeNs window_ns() const;
  /// Rate at which noise events arrive in one event's support neighbourhood [1/s].
  [[nodiscard]] double support_rate() const;

  /// The loop of filter(): Compact = the 32-bit map of the default radius 1 (below), Ba = the
  /// background-activity filter, Hot = the hot-pixel mask and counts.
  template <bool Compact, bool Ba, bool Hot>
  void filter_events(std::span<const Event> in, EventArray& out, FilterStats& s, TimeNs window);
  /// Moves base_ns_ to t_ns and shifts the compact map (see last32_).
  void rebase(TimeNs t_ns);

  int width_, height_;
  DenoiseOptions opt_;
  int radius_, stride_;
  std::vector<std::ptrdiff_t> neighbours_;  ///< offsets into the padded support map
  std::size_t off_offset_ = 0;              ///< where the OFF map starts (0: one shared map)
  /// Padded last-event maps (support): ON, then OFF. Radius 1 with windows up to 2^30 ns (the
  /// default) uses the compact map last32_: int32 nanoseconds relative to base_ns_, re-based
  /// when an event falls outside the int32 range left by the window (every 2.7 s of data);
  /// stamps too old to support any event of the new epoch become kNever32, so the check is the
  /// same as with 64-bit stamps while time does not go back by more than 0.54 s from a
  /// re-basing event. The 8 neighbours are then three 16-byte loads (SSE2) with no branches or
  /// bounds checks. Otherwise last_ holds absolute 64-bit stamps, read one by one.
  bool compact_ = false;
  std::vector<TimeNs> last_;
  std::vector<std::int32_t> last32_;
  TimeNs base_ns_ = 0;
  bool based_ = false;
  std::int64_t keep_from_ = 0;  ///< a re-based stamp below this can support nothing: kNever32
  double image_speed_px_s_ = -1.0;
  /// Events per pixel in the current hot period; the top bit is set where hot_ is (the
  /// per-event loop tests it instead of reading hot_).
  std::vector<std::uint32_t> counts_;
  std::vector<std::uint8_t> hot_;  ///< 1 = masked
  TimeNs period_start_ns_ = -1;
  TimeNs last_t_ns_ = -1;
  FilterState state_;
};

}  // namespace aquaev::representation
