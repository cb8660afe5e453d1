/// `aquaev eval`: ATE and RPE of an estimated trajectory against ground truth (evo-compatible).

#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "aquaev/eval/metrics.hpp"
#include "aquaev/eval/plot.hpp"
#include "aquaev/eval/trajectory.hpp"

#include "commands.hpp"

namespace aquaev::app {
namespace {

struct EvalArgs {
  std::string gt, est, align = "se3", rpe_delta = "1f", plot;
  double t_max_diff = 0.01, t_offset = 0.0;
  bool json = false, exact_stamps = false;
};

std::string stats_row(const std::string& name, const eval::ErrorStats& s) {
  return fmt::format("{:<13} {:>11.6f} {:>11.6f} {:>11.6f} {:>11.6f} {:>11.6f} {:>11.6f} {:>7}\n",
                     name, s.rmse, s.mean, s.median, s.std, s.min, s.max, s.n);
}

void run_eval(const EvalArgs& a) {
  eval::EvalOptions opt;
  opt.align = a.align == "none"   ? eval::Align::kNone
              : a.align == "sim3" ? eval::Align::kSim3
                                  : eval::Align::kSe3;
  opt.t_max_diff_s = a.t_max_diff;
  opt.t_offset_s = a.t_offset;
  opt.rpe_delta = a.rpe_delta;
  opt.exact_stamps = a.exact_stamps;
  const eval::RpeDelta delta = eval::parse_rpe_delta(opt.rpe_delta);  // fail before reading files

  const eval::StampFormats formats{eval::detect_format(a.gt), eval::detect_format(a.est)};
  const eval::Trajectory gt = eval::read_trajectory(a.gt, formats.gt);
  const eval::Trajectory est = eval::read_trajectory(a.est, formats.est);
  const eval::AlignedPair pair = eval::associate_and_align(gt, est, opt, formats);
  eval::AteResult ate = eval::compute_ate(pair);
  ate.n_gt = gt.size();
  ate.n_est = est.size();
  const eval::RpeResult rpe = eval::compute_rpe(pair, delta);
  if (!a.plot.empty()) eval::save_evaluation_plot(a.plot, pair, ate);

  if (a.json) {
    std::cout << eval::to_json(ate, rpe, opt).dump(2) << '\n';
    return;
  }
  std::cout << fmt::format("ground truth: {} ({} poses)\nestimate:     {} ({} poses)\n", a.gt,
                           gt.size(), a.est, est.size());
  std::cout << fmt::format("associated:   {} pairs (t_max_diff {} s, t_offset {} s)\n",
                           pair.assoc.size(), opt.t_max_diff_s, opt.t_offset_s);
  const auto& al = ate.alignment;
  std::cout << fmt::format("alignment:    {}", eval::to_string(al.mode));
  if (al.mode != eval::Align::kNone) {
    std::cout << fmt::format("  t = [{:.6f}, {:.6f}, {:.6f}]", al.t.x(), al.t.y(), al.t.z());
    if (al.mode == eval::Align::kSim3) std::cout << fmt::format("  scale = {:.6f}", al.scale);
  }
  std::cout << "\n\n";
  std::cout << fmt::format("{:<13} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>7}\n", "", "rmse",
                           "mean", "median", "std", "min", "max", "n");
  std::cout << stats_row("ATE [m]", ate.stats);
  if (rpe.translation.n == 0) {
    std::cout << fmt::format("RPE: no pose pair for delta {}\n", eval::to_string(delta));
  } else {
    std::cout << stats_row("RPE [m]", rpe.translation);
    std::cout << stats_row("RPE [deg]", rpe.rotation_deg);
    std::cout << fmt::format("(RPE over consecutive pairs, delta {})\n", eval::to_string(delta));
  }
  if (!a.plot.empty()) std::cout << "plot: " << a.plot << '\n';
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "eval",
      "Absolute trajectory error (ATE) and relative pose error (RPE) of an estimate against "
      "ground truth, computed as evo_ape / evo_rpe do. Trajectories are TUM text or EuRoC CSV "
      "(detected by extension or content). See docs/evaluation.md.");
  auto args = std::make_shared<EvalArgs>();
  cmd->add_option("--gt", args->gt, "Ground-truth trajectory (TUM or EuRoC CSV)")->required();
  cmd->add_option("--est", args->est, "Estimated trajectory (TUM or EuRoC CSV)")->required();
  cmd->add_option("--align", args->align,
                  "Alignment of the estimate: se3 (evo -a), sim3 (evo -as), none")
      ->check(CLI::IsMember({"se3", "sim3", "none"}))
      ->capture_default_str();
  cmd->add_option("--t-max-diff", args->t_max_diff,
                  "Largest stamp difference of an associated pair [s] (evo --t_max_diff)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--t-offset", args->t_offset,
                  "Offset added to estimate stamps [s] (evo --t_offset)")
      ->capture_default_str();
  cmd->add_option("--rpe-delta", args->rpe_delta,
                  "RPE pair distance: <int>f frames or <x>m metres of path (evo --delta with "
                  "--delta_unit f|m)")
      ->capture_default_str();
  cmd->add_flag("--exact-stamps", args->exact_stamps,
                "Associate on exact integer nanoseconds instead of evo's double seconds (differs "
                "from evo only on exact ties and at exactly --t-max-diff)");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of the table");
  cmd->add_option("--plot", args->plot, "Write a PNG: top view after alignment and ATE over time");
  cmd->callback([args] { run_eval(*args); });
}

}  // namespace aquaev::app
