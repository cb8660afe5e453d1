/// `aquaev run`: the whole system on one input, writing trajectory, diagnostics, map and summary.

#include <cstdio>
#include <iostream>

#include <fmt/format.h>
#include <unistd.h>

#include "aquaev/io/event_source.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/run.hpp"

#include "commands.hpp"
#include "input_flags.hpp"
#include "input_warnings.hpp"

namespace aquaev::app {

namespace {

struct RunArgs {
  std::string input, calib, config_file, out_dir, gt;
  bool no_imu = false, serial = false, quiet = false;
  double duration_s = 0.0;
  InputFlags input_flags;
};

void run(const RunArgs& a) {
  pipeline::Config config;
  if (!a.config_file.empty()) io::load_yaml_file(a.config_file, config);
  if (a.no_imu) config.backend.use_imu = false;
  if (a.serial) config.pipeline.serial = true;
  apply_input_flags(a.input_flags, config.input);

  const StereoRig rig = io::load_kalibr(a.calib, "", config.calibration);
  auto source = io::open_event_source(a.input, config.input);
  const auto info = source->info();
  warn_about_input(info);
  if (config.backend.use_imu && !info.has_imu) {
    throw InputError(
        fmt::format("'{}' has no IMU topic '{}'; pass --no-imu to run on stereo events only",
                    a.input, config.input.imu_topic));
  }

  pipeline::RunOptions options;
  options.out_dir = a.out_dir;
  options.gt_path = a.gt;
  options.max_duration_s = a.duration_s;
  const bool terminal = !a.quiet && isatty(STDERR_FILENO) != 0;
  int frame = 0;
  if (terminal) {
    options.on_frame = [&frame](const pipeline::FrameOutput& f, double data_s, double proc_s) {
      if (++frame % 30 != 0) return;
      std::fprintf(stderr,
                   "\r  %7.2f s of data  |  real-time factor %.2f  |  tau %5.1f ms  |  %s   ",
                   data_s, data_s > 0 ? proc_s / data_s : 0.0, f.tau_ms,
                   backend::to_string(f.backend.state));
    };
  }
  const auto s = pipeline::run_sequence(*source, rig, config, options);
  if (terminal) std::fprintf(stderr, "\n");
  warn_about_losses(source->stats());

  std::cout << fmt::format(
      "frames {} (tracked {}), poses {}, data {:.2f} s, processing {:.2f} s, "
      "real-time factor {:.3f}, re-initialisations {}\n",
      s.frames, s.tracked_frames, s.poses, s.duration_s, s.processing_s, s.realtime_factor,
      s.reinitialisations);
  if (s.ate_rmse_m) {
    std::cout << fmt::format("ATE (SE(3)-aligned) rmse {:.4f} m, std {:.4f} m", *s.ate_rmse_m,
                             *s.ate_std_m);
    if (s.path_length_m && *s.path_length_m > 0) {
      std::cout << fmt::format(" ({:.2f} % of the {:.2f} m path)",
                               100.0 * *s.ate_rmse_m / *s.path_length_m, *s.path_length_m);
    }
    std::cout << '\n';
    if (s.ate_time_rmse_m) {
      std::cout << fmt::format("ATE weighted by time (every second alike) rmse {:.4f} m",
                               *s.ate_time_rmse_m);
      if (s.path_length_m && *s.path_length_m > 0)
        std::cout << fmt::format(" ({:.2f} %)", 100.0 * *s.ate_time_rmse_m / *s.path_length_m);
      std::cout << '\n';
    }
  } else if (!a.gt.empty()) {
    std::cout << "ATE: not computed (fewer than 3 estimated poses matched the ground truth)\n";
  }
  if (s.stereo_scale != 0.0 || s.stereo_offset_px != 0.0) {
    // The run's own estimate of the calibration error (docs/calibration.md).
    std::cout << fmt::format(
        "right camera against the calibration: scale {:+.2f} %, horizontal offset {:+.2f} px "
        "(backend.stereo_calib)\n",
        100.0 * s.stereo_scale, s.stereo_offset_px);
  }
  std::cout << fmt::format(
      "outputs: {0}/trajectory.tum {0}/diagnostics.csv {0}/map.ply "
      "{0}/summary.json\n",
      a.out_dir);
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "run",
      "Run stereo event SLAM on an input and write OUT/trajectory.tum (body pose in world per "
      "frame), OUT/diagnostics.csv (per frame: tau, M(tau), features, matches, triangulated, "
      "keyframe, solve ms, state), OUT/map.ply and OUT/summary.json.");
  auto a = std::make_shared<RunArgs>();
  cmd->add_option("--input,-i", a->input,
                  "Event input: ROS1 bag, rosbag2 folder or file, ECD folder, HDF5, Prophesee RAW "
                  "or AEDAT4 file")
      ->required();
  add_input_flags(*cmd, a->input_flags);
  cmd->add_option("--calib", a->calib,
                  "Kalibr calibration: a folder with camchain-imucam.yaml [+ imu.yaml] or the "
                  "camchain file")
      ->required();
  cmd->add_option("--config,-c", a->config_file, "YAML configuration (default: built-in)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", a->out_dir, "Output folder (created if missing)")->required();
  cmd->add_option("--gt", a->gt, "Ground truth (TUM or EuRoC CSV) for the ATE in summary.json")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-imu", a->no_imu, "Stereo events only (ignore the IMU)");
  cmd->add_flag("--serial", a->serial,
                "Reproducible mode: tau search inline, no wall-clock solve budget");
  cmd->add_option("--duration", a->duration_s, "Process at most this many seconds of data")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet,-q", a->quiet, "No progress line");
  cmd->callback([a] { run(*a); });
}

}  // namespace aquaev::app
