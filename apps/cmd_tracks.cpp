/// `aquaev tracks`: the paper's Fig. 7 for any input — the stereo matches of one frame with and
/// without the adaptive disparity prior, drawn over the side-by-side left|right time surfaces.

#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/frontend/frontend.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/kalibr.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"
#include "aquaev/representation/event_filter.hpp"
#include "aquaev/representation/time_surface.hpp"
#include "aquaev/viz/tracks.hpp"

#include "commands.hpp"
#include "input_flags.hpp"
#include "input_warnings.hpp"

namespace aquaev::app {
namespace {

struct TracksArgs {
  std::string input, calib, out = "match.png", config;
  double at_s = 0.0;       ///< seconds from the start of the input
  double tau_ms = 20.0;    ///< time-surface decay
  double history_s = 0.5;  ///< frames processed before `at` so that tracks and priors exist
  double depth_m = -1.0;   ///< overrides frontend.stereo.initial_depth_m when >= 0
  InputFlags input_flags;
};

void run_tracks(const TracksArgs& a) {
  pipeline::Config cfg;
  if (!a.config.empty()) io::load_yaml_file(a.config, cfg);
  apply_input_flags(a.input_flags, cfg.input);
  if (a.depth_m >= 0.0) cfg.frontend.stereo.initial_depth_m = a.depth_m;
  if (!(a.tau_ms > 0.0)) throw InputError("tracks: --tau-ms must be positive");
  const StereoRig rig = io::load_kalibr(a.calib, "", cfg.calibration);
  if (!rig.right) throw InputError("tracks: " + a.calib + " has no second camera");
  auto source = io::open_event_source(a.input, cfg.input);
  const io::SourceInfo info = source->info();
  warn_about_input(info);
  if (!info.has_right) throw InputError("tracks: " + a.input + " has no right event stream");
  if (info.width > 0 && (info.width != rig.left->width() || info.height != rig.left->height())) {
    throw InputError(fmt::format("tracks: the input is {}x{} but {} says {}x{}", info.width,
                                 info.height, a.calib, rig.left->width(), rig.left->height()));
  }
  const TimeNs t_target = info.t_begin_ns + from_seconds(a.at_s);
  if (info.t_end_ns > info.t_begin_ns && t_target > info.t_end_ns) {
    throw InputError(fmt::format("tracks: --at {} s is after the end of the input ({:.3f} s)",
                                 a.at_s, to_seconds(info.t_end_ns - info.t_begin_ns)));
  }
  const TimeNs t_start = t_target - from_seconds(a.history_s);

  frontend::FrontendOptions with_opt = cfg.frontend, without_opt = cfg.frontend;
  with_opt.stereo.prior = frontend::PriorMode::kAdaptive;
  without_opt.stereo.prior = frontend::PriorMode::kNone;
  frontend::Frontend with(with_opt, rig), without(without_opt, rig);
  representation::TimeSurface ts_l(rig.left->width(), rig.left->height(),
                                   cfg.representation.time_surface);
  representation::TimeSurface ts_r(rig.right->width(), rig.right->height(),
                                   cfg.representation.time_surface);
  // Denoised as in the pipeline (representation.denoise).
  representation::EventFilter filter_l(rig.left->width(), rig.left->height(),
                                       cfg.representation.denoise);
  representation::EventFilter filter_r(rig.right->width(), rig.right->height(),
                                       cfg.representation.denoise);
  EventArray kept;

  cv::Mat img_l, img_r;
  FrameTracks tr_with, tr_without;
  int frames = 0;
  TimeNs t_frame = 0;
  while (auto p = source->next()) {
    kept.clear();
    filter_l.filter(p->left, kept);
    ts_l.update(kept);
    kept.clear();
    filter_r.filter(p->right, kept);
    ts_r.update(kept);
    if (p->t_ref_ns < t_start) continue;
    ts_l.render(p->t_ref_ns, a.tau_ms, img_l);
    ts_r.render(p->t_ref_ns, a.tau_ms, img_r);
    tr_with = with.process(p->t_ref_ns, img_l, img_r);
    tr_without = without.process(p->t_ref_ns, img_l, img_r);
    t_frame = p->t_ref_ns;
    ++frames;
    if (p->t_ref_ns >= t_target) break;
  }
  if (frames == 0) {
    throw InputError(fmt::format("tracks: {} has no packet after {:.3f} s", a.input,
                                 to_seconds(t_start - info.t_begin_ns)));
  }
  const int n = static_cast<int>(tr_with.features.size());
  const cv::Mat top =
      viz::draw_stereo_tracks(img_l, img_r, tr_without, cv::Scalar(60, 60, 255),
                              fmt::format("without prior: {} pairs of {} features",
                                          tr_without.stereo_count(), tr_without.features.size()));
  const cv::Mat bottom = viz::draw_stereo_tracks(
      img_l, img_r, tr_with, cv::Scalar(80, 255, 80),
      fmt::format("with prior: {} pairs of {} features", tr_with.stereo_count(), n));
  cv::Mat fig;
  cv::vconcat(top, bottom, fig);
  if (!cv::imwrite(a.out, fig)) throw InputError("tracks: cannot write " + a.out);
  std::cout << fmt::format(
      "{}: frame at {:.3f} s ({} frames processed from {:.3f} s), {} features; stereo pairs "
      "without prior {}, with prior {}\n",
      a.out, to_seconds(t_frame - info.t_begin_ns), frames,
      to_seconds(std::max(t_start, info.t_begin_ns) - info.t_begin_ns), n,
      tr_without.stereo_count(), tr_with.stereo_count());
}

}  // namespace

void add_tracks_command(CLI::App& app) {
  auto args = std::make_shared<TracksArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tracks",
      "Draw the stereo matches of one frame with and without the adaptive disparity prior (the "
      "paper's Fig. 7): left|right time surfaces side by side, top row without the prior, bottom "
      "row with it. Frames from --history seconds before --at are processed first so that tracks "
      "and disparity priors exist.");
  cmd->add_option("-i,--input", args->input,
                  "Bag file, ECD folder, HDF5, Prophesee RAW or AEDAT4 file")
      ->required();
  add_input_flags(*cmd, args->input_flags);
  cmd->add_option("--calib", args->calib, "Kalibr camchain YAML or calibration folder")->required();
  cmd->add_option("--at", args->at_s, "Frame time [s from the start of the input]")->required();
  cmd->add_option("-o,--out", args->out, "Output PNG")->capture_default_str();
  cmd->add_option("-c,--config", args->config, "Configuration YAML (input and frontend sections)");
  cmd->add_option("--tau-ms", args->tau_ms, "Time-surface decay [ms]")->capture_default_str();
  cmd->add_option("--history", args->history_s, "Seconds processed before --at")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--depth", args->depth_m,
                  "Expected depth [m] seeding the prior before any match (overrides "
                  "frontend.stereo.initial_depth_m; 0 = zero disparity)");
  cmd->callback([args] { run_tracks(*args); });
}

}  // namespace aquaev::app
