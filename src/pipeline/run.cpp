#include "aquaev/pipeline/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/eval/metrics.hpp"
#include "aquaev/eval/trajectory.hpp"

namespace aquaev::pipeline {

namespace {

std::ofstream open_output(const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw InputError(fmt::format("cannot write '{}'", path.string()));
  return out;
}

/// A free-text value as one CSV field: commas (the separator) become semicolons.
std::string csv_field(std::string text) {
  std::replace(text.begin(), text.end(), ',', ';');
  return text;
}

/// The diagnostics.csv columns (docs/pipeline.md).
constexpr const char* kDiagnosticsHeader =
    "t_s,tracked,tau_ms,metric,tau_stage,events_left,events_right,features,"
    "stereo_matches,triangulated,new_depths,keyframe,state,solve_ms,solver_iterations,"
    "reproj_rms_px,ts_ms,frontend_ms,backend_ms,total_ms,reinitialisations,failure,"
    "metric_ms,bo_ms,search_ms,prior_ms,tracked_landmarks,kept_left,kept_right,"
    "noise_rate_hz,masked_pixels,kept_fraction,tau_lo_ms,tau_hi_ms,image_speed_px_s,"
    "escalated,coasting,still,epipolar_offset_px,pos_sigma_m,rot_sigma_deg,events_ms,speed_ms,"
    "tau_ctrl_ms,zupt,stereo_offset_px,stereo_scale";

std::string diagnostics_row(const FrameOutput& f) {
  const auto& b = f.backend;
  return fmt::format(
      "{},{},{:.4f},{:.6g},{},{},{},{},{},{},{},{},{},{:.3f},{},{:.4f},{:.4f},{:.4f},{:.4f},"
      "{:.4f},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{},{},{},{:.4f},{},{:.4f},{:.3f},{:.3f},{:.2f},{},"
      "{},{},{:.3f},{:.4g},{:.4g},{:.4f},{:.4f},{:.4f},{},{:.3f},{:.5f}",
      eval::format_seconds(f.t_ns), f.tracked ? 1 : 0, f.tau_ms, f.metric, f.tau_stage,
      f.events_left, f.events_right, f.features, f.stereo_matches, b.triangulated, b.new_depths,
      b.keyframe ? 1 : 0, backend::to_string(b.state), b.solve_ms, b.solver_iterations,
      b.reproj_rms_px, f.ts_ms, f.frontend_ms, f.backend_ms, f.total_ms, b.reinitialisations,
      csv_field(b.failure), f.metric_ms, f.bo_ms, f.search_ms, f.prior_ms, b.tracked_landmarks,
      f.kept_left, f.kept_right, f.noise_rate_hz, f.masked_pixels, f.kept_fraction, f.tau_lo_ms,
      f.tau_hi_ms, f.image_speed_px_s, b.escalated ? 1 : 0, b.coasting ? 1 : 0, f.still ? 1 : 0,
      f.epipolar_offset_px, b.position_sigma_m(), b.rotation_sigma_deg(), f.events_ms, f.speed_ms,
      f.tau_ctrl_ms, b.stationary ? 1 : 0, b.stereo_offset_px, b.stereo_scale);
}

std::string ply_vertex(const backend::MapPoint& p) {
  return fmt::format("{:.5f} {:.5f} {:.5f} {}\n", p.p_w.x(), p.p_w.y(), p.p_w.z(), p.observations);
}

/// map.ply: the vertices already streamed to `part` (count `streamed`, copied as they are), then
/// `points`.
void write_ply(const std::filesystem::path& path, const std::filesystem::path& part,
               std::uint64_t streamed, const std::vector<backend::MapPoint>& points) {
  auto out = open_output(path);
  out << "ply\nformat ascii 1.0\ncomment AquaEV map: landmarks in the world frame [m]\n"
      << "element vertex " << streamed + points.size() << "\nproperty float x\nproperty float y\n"
      << "property float z\nproperty int observations\nend_header\n";
  if (streamed > 0) {
    std::ifstream in(part, std::ios::binary);
    if (!in) throw InputError(fmt::format("cannot read '{}'", part.string()));
    out << in.rdbuf();
  }
  for (const auto& p : points) out << ply_vertex(p);
  if (!out) throw InputError(fmt::format("cannot write '{}'", path.string()));
}

/// Fraction of [t0, t1] covered by the intervals between consecutive estimated poses that are at
/// most max_gap_s apart.
double pose_coverage(const eval::Trajectory& estimate, TimeNs t0, TimeNs t1, double max_gap_s) {
  if (t1 <= t0) return 0.0;
  const TimeNs max_gap = from_seconds(max_gap_s);
  TimeNs covered = 0;
  for (std::size_t i = 1; i < estimate.size(); ++i) {
    const TimeNs a = std::max(t0, estimate[i - 1].t_ns), b = std::min(t1, estimate[i].t_ns);
    if (estimate[i].t_ns - estimate[i - 1].t_ns <= max_gap && b > a) covered += b - a;
  }
  return static_cast<double>(covered) / static_cast<double>(t1 - t0);
}

}  // namespace

nlohmann::json RunSummary::to_json() const {
  nlohmann::json j{{"frames", frames},
                   {"tracked_frames", tracked_frames},
                   {"poses", poses},
                   {"duration_s", duration_s},
                   {"processing_s", processing_s},
                   {"realtime_factor", realtime_factor},
                   {"reinitialisations", reinitialisations},
                   {"map_points", map_points},
                   {"map_points_dropped", map_points_dropped},
                   {"stereo_scale", stereo_scale},
                   {"stereo_offset_px", stereo_offset_px}};
  if (ate_rmse_m) j["ate_rmse_m"] = *ate_rmse_m;
  if (ate_std_m) j["ate_std_m"] = *ate_std_m;
  if (ate_time_rmse_m) j["ate_time_rmse_m"] = *ate_time_rmse_m;
  if (path_length_m) j["gt_path_length_m"] = *path_length_m;
  if (first_pose_s) j["first_pose_s"] = *first_pose_s;
  if (coverage) j["coverage"] = *coverage;
  return j;
}

std::optional<PoseStamped> frame_pose(const FrameOutput& frame) {
  if (!frame.tracked || !frame.backend.pose_valid) return std::nullopt;
  PoseStamped p;
  p.t_ns = frame.t_ns;
  p.p_w_b = frame.backend.T_w_b.translation();
  p.q_w_b = Eigen::Quaterniond(frame.backend.T_w_b.linear()).normalized();
  return p;
}

RunRecorder::RunRecorder(const std::string& out_dir, const std::string& gt_path,
                         std::vector<std::string> extra_columns)
    : dir_(out_dir), extra_columns_(extra_columns.size()) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec)
    throw InputError(
        fmt::format("cannot create output folder '{}': {}", dir_.string(), ec.message()));
  // Read the ground truth first: a bad file should fail before minutes of processing.
  if (!gt_path.empty()) gt_ = eval::read_trajectory(gt_path);
  diagnostics_ = open_output(dir_ / "diagnostics.csv");
  diagnostics_ << kDiagnosticsHeader;
  for (const auto& c : extra_columns) diagnostics_ << ',' << c;
  diagnostics_ << '\n';
}

void RunRecorder::add_map_points(const std::vector<backend::MapPoint>& points) {
  if (points.empty()) return;
  if (!map_part_.is_open()) map_part_ = open_output(dir_ / "map.ply.part");
  for (const auto& p : points) map_part_ << ply_vertex(p);
  map_part_points_ += points.size();
}

void RunRecorder::add(const FrameOutput& frame, double processing_s,
                      std::span<const double> extra) {
  if (extra.size() != extra_columns_)
    throw std::logic_error("RunRecorder::add: one value per extra column expected");
  if (t_begin_ < 0) t_begin_ = frame.t_ns;
  t_last_ = frame.t_ns;
  ++summary_.frames;
  summary_.tracked_frames += frame.tracked ? 1 : 0;
  summary_.processing_s += processing_s;
  summary_.reinitialisations = frame.backend.reinitialisations;
  summary_.stereo_scale = frame.backend.stereo_scale;
  summary_.stereo_offset_px = frame.backend.stereo_offset_px;
  if (auto p = frame_pose(frame)) estimate_.push_back(*p);
  diagnostics_ << diagnostics_row(frame);
  for (double v : extra) diagnostics_ << fmt::format(",{:.6g}", v);
  diagnostics_ << std::endl;  // flushed: the rows survive a killed run
}

RunSummary RunRecorder::finish(const Odometry& odometry, const nlohmann::json& extra_summary) {
  summary_.poses = static_cast<int>(estimate_.size());
  summary_.duration_s = t_begin_ >= 0 ? to_seconds(t_last_ - t_begin_) : 0.0;
  summary_.realtime_factor =
      summary_.duration_s > 0 ? summary_.processing_s / summary_.duration_s : 0.0;
  summary_.reinitialisations = odometry.estimator_stats().reinitialisations;
  diagnostics_.close();

  eval::write_trajectory((dir_ / "trajectory.tum").string(), estimate_,
                         eval::TrajectoryFormat::kTum);
  const auto remaining = odometry.map_points();
  const std::filesystem::path part = dir_ / "map.ply.part";
  if (map_part_.is_open()) map_part_.close();
  write_ply(dir_ / "map.ply", part, map_part_points_, remaining);
  std::filesystem::remove(part);
  summary_.map_points = map_part_points_ + remaining.size();
  summary_.map_points_dropped = odometry.map_points_dropped();

  // The recording starts at the source's first stamp (any stream), else at the first frame.
  const TimeNs start =
      t_recording_ > 0 && t_begin_ >= 0 ? std::min(t_recording_, t_begin_) : t_begin_;
  if (!estimate_.empty()) summary_.first_pose_s = to_seconds(estimate_.front().t_ns - start);
  if (gt_) {
    summary_.path_length_m = eval::path_length(*gt_);
    if (!gt_->empty() && t_begin_ >= 0) {
      summary_.coverage =
          pose_coverage(estimate_, std::max(gt_->front().t_ns, start),
                        std::min(gt_->back().t_ns, t_last_), RunSummary::kCoverageMaxGapS);
    }
    if (estimate_.size() >= 3) {
      try {
        const auto ate = eval::compute_ate(*gt_, estimate_, eval::EvalOptions{});
        summary_.ate_rmse_m = ate.stats.rmse;
        summary_.ate_std_m = ate.stats.std;
        summary_.ate_time_rmse_m =
            eval::compute_ate_time_weighted(*gt_, estimate_, eval::EvalOptions{},
                                            RunSummary::kCoverageMaxGapS)
                .rmse_m;
      } catch (const InputError&) {
        // Too few associated poses: summary.json then has no ATE; poses says why.
      }
    }
  }
  nlohmann::json j = summary_.to_json();
  if (!extra_summary.is_null()) j.update(extra_summary);
  auto out = open_output(dir_ / "summary.json");
  out << j.dump(2) << '\n';
  return summary_;
}

RunSummary run_sequence(io::EventSource& source, const StereoRig& rig, const Config& config,
                        const RunOptions& options) {
  RunRecorder recorder(options.out_dir, options.gt_path);
  recorder.set_recording_start(source.info().t_begin_ns);
  Odometry odometry(config, rig);
  TimeNs t_begin = -1;
  while (auto packet = source.next()) {
    if (t_begin < 0) t_begin = packet->t_ref_ns;
    if (options.max_duration_s > 0 &&
        to_seconds(packet->t_ref_ns - t_begin) > options.max_duration_s) {
      break;
    }
    const auto start = std::chrono::steady_clock::now();
    const FrameOutput frame = odometry.process(*packet);
    recorder.add(frame,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    recorder.add_map_points(odometry.take_archived_map_points());
    if (options.on_frame) {
      options.on_frame(frame, to_seconds(packet->t_ref_ns - t_begin),
                       recorder.summary().processing_s);
    }
  }
  return recorder.finish(odometry);
}

}  // namespace aquaev::pipeline
