#pragma once
/// \file Online estimate of a constant epipolar offset of a stereo rig from the signed epipolar
/// distances of the matches (docs/frontend.md, "Epipolar offset estimate").

#include <vector>

#include "aquaev/frontend/options.hpp"

namespace aquaev::frontend {

/// A decaying histogram of signed epipolar distances over a fixed window around the calibration
/// (±search_px): every frame's votes are added, the older ones decay by (1 - alpha) per frame,
/// and the offset is the histogram's peak once the peak stands out of the background. The
/// window does not follow the estimate, so wrong matches cannot pull it along (a median over a
/// window centred on the estimate can walk away when few matches are right).
class EpipolarOffsetEstimator {
 public:
  explicit EpipolarOffsetEstimator(const EpipolarOffsetOptions& options);

  /// One match's signed epipolar distance [px] (ignored outside ±search_px).
  void vote(double distance_px);
  /// Ends a frame: decays the history, adds this frame's votes and updates the estimate.
  void end_frame();

  /// The current estimate [px] (0 until a peak stands out).
  [[nodiscard]] double offset_px() const { return offset_px_; }
  /// Votes in the last frame.
  [[nodiscard]] int frame_votes() const { return last_votes_; }
  /// Whether the peak currently stands out (the estimate was updated by the last frame).
  [[nodiscard]] bool locked() const { return locked_; }

 private:
  EpipolarOffsetOptions opt_;
  std::vector<double> hist_, frame_, smooth_;
  int frame_votes_ = 0;  ///< votes of the frame being collected
  int last_votes_ = 0;   ///< votes of the last ended frame
  double offset_px_ = 0.0;
  bool locked_ = false;
};

}  // namespace aquaev::frontend
