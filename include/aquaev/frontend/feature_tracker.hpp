#pragma once
/// \file Feature detection and temporal KLT tracking on the left time surface.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "aquaev/core/camera.hpp"
#include "aquaev/frontend/corner_detector.hpp"
#include "aquaev/frontend/options.hpp"
#include "aquaev/frontend/pyramid.hpp"

namespace aquaev::frontend {

/// One feature of the current frame.
struct Track {
  std::uint64_t id = 0;                          ///< unique per tracker instance, increasing
  cv::Point2f uv;                                ///< distorted pixel on the left time surface
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();  ///< undistorted normalized coordinates
  int age = 0;                 ///< frames tracked so far (0 = detected in this frame)
  std::int64_t ref_frame = 0;  ///< frame number of the drift-control reference
  cv::Point2f ref_uv;          ///< position in the reference frame
  /// Static-track check: where the track has stood (within static_radius_px) since, and the
  /// scene's accumulated median flow at that moment.
  cv::Point2f still_uv;
  double still_flow_px = 0.0;
};

/// Counts and timings of one FeatureTracker::process call.
struct TrackerStats {
  int previous = 0;           ///< features entering the frame
  int tracked = 0;            ///< survived KLT, forward-backward, border and RANSAC
  int klt_failed = 0;         ///< KLT status 0 (lost), left the image border or undistortion failed
  int fb_rejected = 0;        ///< forward-backward error above eps_fb_px
  int ransac_rejected = 0;    ///< outliers of the fundamental-matrix RANSAC
  int thinned = 0;            ///< dropped for being too close to an older track
  int refined = 0;            ///< positions refined against their reference frame
  int refine_rejected = 0;    ///< refinements that failed or moved too far (reference restarted)
  int detected = 0;           ///< new features
  int static_rejected = 0;    ///< tracks that stood still while the scene moved
  double median_flow_px = 0;  ///< median frame-to-frame motion of the tracked features [px]
  int klt_levels = 0;         ///< pyramid levels of the frame-to-frame KLT (adaptive_levels)
  int klt_retried = 0;        ///< points tracked again with klt.max_level after failing
  /// Resuming after a hold: tracks searched from an earlier, richer frame, and how many frames
  /// before the last tracked one that frame was (0: the last one was the richest).
  int resumed = 0;
  int resume_frames_back = 0;
  double klt_ms = 0, ransac_ms = 0, detect_ms = 0;
};

/// Detects Shi-Tomasi corners on the left time surface and tracks them from frame to frame with
/// pyramidal KLT, a forward-backward check and fundamental-matrix RANSAC on undistorted pixels.
class FeatureTracker {
 public:
  FeatureTracker(const TrackerOptions& options, std::shared_ptr<const CameraModel> camera);

  /// Tracks the previous frame's features into `image` (whose pyramid is `pyramid`, built with a
  /// spec covering options.klt), drops outliers, thins by age (oldest kept first) and tops up
  /// with new detections. The pyramid is kept (shallow copy) as the next frame's reference.
  /// `resume_after_hold`: the tracks were held unchanged while the image stood still; they are
  /// searched from the richest recent frame (TrackerOptions::resume_span).
  TrackerStats process(const cv::Mat& image, const Pyramid& pyramid,
                       bool resume_after_hold = false);

  /// Features of the last processed frame.
  [[nodiscard]] const std::vector<Track>& tracks() const { return tracks_; }
  /// Forgets all features (ids keep increasing).
  void reset();

 private:
  /// A tracked frame kept for resuming after a hold.
  struct RecentFrame {
    Pyramid pyramid;                                        ///< empty: an unused slot
    std::vector<std::pair<std::uint64_t, cv::Point2f>> uv;  ///< track positions, by id
  };

  void track_temporal(const Pyramid& pyramid, TrackerStats& stats, bool resume);
  /// Resume KLT: tracks found in the richest recent frame are searched from there (started at
  /// their held positions), the others from the last frame. False when the last frame is the
  /// richest (the ordinary KLT runs).
  bool resume_klt(const Pyramid& pyramid, std::vector<cv::Point2f>& p1,
                  std::vector<unsigned char>& converged, std::vector<unsigned char>& ok,
                  TrackerStats& stats);
  void remember_frame(const Pyramid& pyramid);
  void refine_against_references(const Pyramid& pyramid, std::vector<cv::Point2f>& p1,
                                 const std::vector<unsigned char>& ok, TrackerStats& stats);
  void reject_ransac(std::vector<Eigen::Vector2d>& prev_xn, TrackerStats& stats);
  void thin_and_detect(const cv::Mat& image, TrackerStats& stats);
  /// Drops tracks that stood still while the scene's median flow moved static_motion_px.
  void reject_static(const std::vector<cv::Point2f>& prev_uv, TrackerStats& stats);

  TrackerOptions opt_;
  std::shared_ptr<const CameraModel> camera_;
  Pyramid prev_pyramid_;
  MotionBound motion_;               ///< recent frame-to-frame motion: the KLT's levels
  std::vector<Pyramid> history_;     ///< pyramids of the last reference_span frames (ring)
  std::vector<RecentFrame> recent_;  ///< the last resume_span frames (ring, by frame_)
  std::int64_t frame_ = -1;          ///< number of the frame being processed
  std::vector<Track> tracks_;
  std::uint64_t next_id_ = 0;
  double flow_px_ = 0.0;  ///< accumulated median flow of the tracks since the start [px]
  cv::Mat mask_;
  CornerDetector detector_;
  cv::Mat active_, density_, supported_;  ///< support scratch (thin_and_detect)
};

}  // namespace aquaev::frontend
