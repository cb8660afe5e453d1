#pragma once
/// \file The running system: one process() per stereo event packet, a list of named stages
/// (time surfaces -> tau -> front end -> back end). Owns and joins the tau worker.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "aquaev/backend/estimator.hpp"
#include "aquaev/core/camera.hpp"
#include "aquaev/core/types.hpp"
#include "aquaev/frontend/frontend.hpp"
#include "aquaev/pipeline/config.hpp"
#include "aquaev/pipeline/imu_change.hpp"
#include "aquaev/pipeline/map_archive.hpp"
#include "aquaev/representation/event_filter.hpp"
#include "aquaev/representation/tau_controller.hpp"
#include "aquaev/representation/time_surface.hpp"
#include "aquaev/representation/ts_metric.hpp"

namespace aquaev::pipeline {

/// Everything known about one processed packet (one row of diagnostics.csv).
struct FrameOutput {
  TimeNs t_ns = 0;
  bool tracked = false;  ///< the packet went through the front and back end
  /// A standstill frame: the back end got the last frame's tracks unchanged (hold_when_still).
  bool still = false;
  double tau_ms = 0.0;  ///< decay used for this frame's time surfaces
  /// tau rule `bounded`: the range tau was held in, and the image speed it came from [px/s]
  /// (-1 = unknown).
  double tau_lo_ms = 0.0, tau_hi_ms = 0.0, image_speed_px_s = -1.0;
  double metric = 0.0;    ///< M(tau) of the left time surface (NaN when not evaluated)
  std::string tau_stage;  ///< "waiting" (for stage 1), "bayes_opt", "frozen" or "online"
  int events_left = 0, events_right = 0;  ///< events in the packet (before denoising)
  /// Denoising (representation/event_filter.hpp): events that reached the time surfaces, the
  /// estimated background activity [events/s per pixel] and the pixels masked as hot (left
  /// camera; kept_fraction over both cameras).
  int kept_left = 0, kept_right = 0;
  double noise_rate_hz = 0.0;
  int masked_pixels = 0;
  double kept_fraction = 1.0;
  int features = 0, stereo_matches = 0;
  /// Epipolar offset estimate of the stereo matcher [right px] (frontend.stereo.epipolar_offset).
  double epipolar_offset_px = 0.0;
  backend::FrameResult backend;
  double ts_ms = 0.0, frontend_ms = 0.0, backend_ms = 0.0, total_ms = 0.0;
  /// Per-module timings for Table IV [ms]; 0 when the module did not run on this frame:
  /// metric_ms one M(tau) of the left surface, bo_ms stage 1 (the frame it ran), search_ms the
  /// tau controller's call (an online round only when run inline, i.e. serial mode), prior_ms
  /// the adaptive disparity prior.
  double metric_ms = 0.0, bo_ms = 0.0, search_ms = 0.0, prior_ms = 0.0;
  /// The stages before tracking, on every packet [ms] (`aquaev bench cost`): events_ms
  /// denoising and the time-surface update (integrate_events), speed_ms the image speed,
  /// tau_ctrl_ms the tau controller's call (includes bo_ms / search_ms when those ran).
  double events_ms = 0.0, speed_ms = 0.0, tau_ctrl_ms = 0.0;
};

/// Stereo event odometry: feed packets in time order, read poses out.
class Odometry {
 public:
  Odometry(const Config& config, const StereoRig& rig);
  ~Odometry();
  Odometry(const Odometry&) = delete;
  Odometry& operator=(const Odometry&) = delete;

  /// Processes one packet. Every event updates the time surfaces, even when the packet is too
  /// sparse to be tracked.
  FrameOutput process(const StereoEventPacket& packet);

  /// Landmarks of the map so far: the archived ones not yet taken (oldest first, at most
  /// pipeline.map_archive_max_points) and the estimator's current ones.
  [[nodiscard]] std::vector<backend::MapPoint> map_points() const;
  /// Moves the archived landmarks out (to stream the map to disk); map_points() keeps the rest.
  [[nodiscard]] std::vector<backend::MapPoint> take_archived_map_points();
  /// Archived landmarks dropped because nobody took them and the archive was full.
  [[nodiscard]] std::uint64_t map_points_dropped() const { return archive_.dropped(); }
  /// Archived landmarks held now (for the soak bench).
  [[nodiscard]] std::size_t archived_map_points() const { return archive_.size(); }
  [[nodiscard]] const backend::EstimatorStats& estimator_stats() const;
  [[nodiscard]] const Config& config() const { return config_; }
  /// The last rendered left/right time surfaces (for figures).
  [[nodiscard]] const cv::Mat& time_surface_left() const { return ts_img_left_; }
  [[nodiscard]] const cv::Mat& time_surface_right() const { return ts_img_right_; }
  /// The features and stereo matches of the last tracked frame (the live node's track image).
  [[nodiscard]] const FrameTracks& last_tracks() const { return tracks_; }

 private:
  void integrate_events(const StereoEventPacket& packet, FrameOutput& out);
  bool choose_tau(TimeNs t_ref_ns, FrameOutput& out);  ///< false while stage 1 waits
  void render_time_surfaces(TimeNs t_ref_ns, double tau_ms, FrameOutput& out);
  void track(TimeNs t_ref_ns, FrameOutput& out);
  void estimate(FrameOutput& out);
  void update_tau_stage(const FrameOutput& out);
  /// Whether this packet is a standstill frame (PipelineOptions::hold_when_still).
  [[nodiscard]] bool holding_still() const;
  /// Whether the image moved enough since the last tracked frame (PipelineOptions::
  /// frame_min_flow_px) for this packet to be tracked.
  [[nodiscard]] bool frame_due(TimeNs t_ref_ns) const;
  /// The left surface's median normal edge speed [px/s] (< 0 = unknown), for tau and denoising.
  void measure_image_speed(TimeNs t_ref_ns);

  Config config_;
  StereoRig rig_;
  representation::EventFilter filter_left_, filter_right_;
  EventArray kept_;  ///< scratch: the packet's events that survived denoising
  representation::TimeSurface ts_left_, ts_right_;
  std::unique_ptr<representation::TauController> tau_;
  representation::TsMetric metric_;  ///< M(tau) of each frame's left surface (diagnostics)
  frontend::Frontend frontend_;
  backend::Estimator estimator_;
  MapArchive archive_;  ///< landmarks that left the estimator's window, bounded
  cv::Mat ts_img_left_, ts_img_right_;
  FrameTracks tracks_;
  double image_speed_px_s_ = -1.0;
  double gyro_flow_px_s_ = -1.0;  ///< focal length x the packet's largest |gyro| (< 0: no IMU)
  std::vector<ImuSample> imu_pending_;
  TimeNs t_first_ns_ = -1;
  int events_since_frame_ = 0;
  bool last_frame_tracking_ = false;  ///< the last frame left the back end tracking
  bool resume_pending_ = false;       ///< frames were held since the last tracked one
  bool speed_measured_ = false;       ///< the image speed has been known at least once
  /// First packet of the last hold, until a tracked frame after it gives a tracks' speed.
  TimeNs hold_since_ns_ = -1;
  bool hold_measured_ = false;      ///< the last hold began on a measured low speed (a stop)
  ImuChangeTest imu_change_;        ///< whether the IMU shows a change of motion
  bool sparse_motion_ = false;      ///< moving on a sparse surface: the speed from longer windows
  double hold_speed_px_s_ = -1.0;   ///< normal speed over the events since the hold began
  double track_speed_px_s_ = -1.0;  ///< tracks' median flow at the last tracked frame [px/s]
  TimeNs last_track_ns_ = -1;       ///< time of the last tracked frame
};

/// The configuration as the pipeline will use it: in serial mode the tau worker runs inline and
/// the back end's wall-clock budget is lifted (documented in docs/pipeline.md).
Config effective_config(Config config);

}  // namespace aquaev::pipeline
