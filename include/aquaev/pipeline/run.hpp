#pragma once
/// \file Runs the pipeline over a whole input and writes the run's files: trajectory.tum,
/// diagnostics.csv, map.ply and summary.json (docs/pipeline.md describes each).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "aquaev/core/camera.hpp"
#include "aquaev/eval/trajectory.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/pipeline/config.hpp"
#include "aquaev/pipeline/odometry.hpp"

namespace aquaev::pipeline {

/// Where a run writes and what it compares against.
struct RunOptions {
  std::string out_dir;          ///< created if missing
  std::string gt_path;          ///< optional TUM/EuRoC ground truth for the ATE in summary.json
  double max_duration_s = 0.0;  ///< stop after this much data (0 = all)
  /// Called after each packet with the frame and the data/processing seconds so far.
  std::function<void(const FrameOutput&, double data_s, double processing_s)> on_frame;
};

/// The figures of summary.json.
struct RunSummary {
  int frames = 0;                ///< packets processed
  int tracked_frames = 0;        ///< packets that went through the front and back end
  int poses = 0;                 ///< poses written to trajectory.tum
  double duration_s = 0.0;       ///< data time covered
  double processing_s = 0.0;     ///< wall time spent in Odometry::process
  double realtime_factor = 0.0;  ///< processing_s / duration_s (< 1 is faster than real time)
  int reinitialisations = 0;
  std::uint64_t map_points = 0;          ///< landmarks in map.ply
  std::uint64_t map_points_dropped = 0;  ///< archived landmarks dropped (map_archive_max_points)
  std::optional<double> ate_rmse_m, ate_std_m;
  /// The ATE with every second weighted alike (eval::compute_ate_time_weighted, gaps as for
  /// coverage): the per-pose ATE depends on the pose rate, which follows the image motion.
  std::optional<double> ate_time_rmse_m;
  std::optional<double> path_length_m;  ///< of the ground truth, when given
  /// Data time from the start of the recording (the source's first stamp) to the first estimated
  /// pose [s]; none without a pose.
  std::optional<double> first_pose_s;
  /// With ground truth: the fraction of its time span (within the processed data) covered by
  /// estimated poses; a gap longer than kCoverageMaxGapS between two poses is not covered.
  std::optional<double> coverage;
  static constexpr double kCoverageMaxGapS = 0.5;
  /// The back end's estimate of the right camera's correction at the last frame
  /// (backend.stereo_calib): scale s (a focal-length error relative to the left) and offset [px].
  double stereo_scale = 0.0;
  double stereo_offset_px = 0.0;
  nlohmann::json to_json() const;
};

/// The files of a run, shared by `aquaev run` and the live ROS node: diagnostics.csv row by row as
/// frames come (flushed, so a run that is killed keeps its rows), then trajectory.tum, map.ply and
/// summary.json at the end. Creates the folder and reads the ground truth first, so a bad path
/// fails before any processing.
class RunRecorder {
 public:
  /// `extra_columns` are appended to each diagnostics.csv row (the live node's queue figures).
  RunRecorder(const std::string& out_dir, const std::string& gt_path,
              std::vector<std::string> extra_columns = {});
  /// One processed frame; `processing_s` is the wall time its Odometry::process took;
  /// `extra` holds one value per extra column.
  void add(const FrameOutput& frame, double processing_s, std::span<const double> extra = {});
  /// Landmarks that left the estimator's window (Odometry::take_archived_map_points): appended to
  /// a part file at once, so that the map of a long run is not held in memory; finish() writes
  /// map.ply from it and the odometry's remaining points.
  void add_map_points(const std::vector<backend::MapPoint>& points);
  /// The recording's first stamp (any stream), from which summary.json's first_pose_s counts;
  /// without it, the first frame's time.
  void set_recording_start(TimeNs t_ns) { t_recording_ = t_ns; }
  /// Writes trajectory.tum, map.ply and summary.json (with `extra_summary` merged into it).
  RunSummary finish(const Odometry& odometry, const nlohmann::json& extra_summary = {});
  [[nodiscard]] const RunSummary& summary() const { return summary_; }
  [[nodiscard]] const eval::Trajectory& trajectory() const { return estimate_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::optional<eval::Trajectory> gt_;
  std::size_t extra_columns_;
  std::ofstream diagnostics_;
  std::ofstream map_part_;  ///< map.ply.part: streamed landmarks (add_map_points)
  std::uint64_t map_part_points_ = 0;
  eval::Trajectory estimate_;
  RunSummary summary_;
  TimeNs t_begin_ = -1, t_last_ = -1;
  TimeNs t_recording_ = 0;
};

/// The pose of a frame as a trajectory entry, when it has one (tracked, pose valid).
std::optional<PoseStamped> frame_pose(const FrameOutput& frame);

/// Runs `source` through an Odometry and writes the outputs into options.out_dir.
RunSummary run_sequence(io::EventSource& source, const StereoRig& rig, const Config& config,
                        const RunOptions& options);

}  // namespace aquaev::pipeline
