/// `aquaev tau-curve`: M(tau), entropy, mean gradient and mean coherence against tau at chosen
/// times of an event input (the paper's Fig. 2), with the stage-1 BO estimate marked; CSV + PNG +
/// time-surface images.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"
#include "aquaev/representation/bayes_opt.hpp"
#include "aquaev/representation/synthetic_events.hpp"
#include "aquaev/representation/tau_controller.hpp"
#include "aquaev/representation/tau_curve.hpp"
#include "aquaev/viz/plot.hpp"

#include "commands.hpp"
#include "input_flags.hpp"
#include "input_warnings.hpp"

namespace aquaev::app {
namespace {

namespace rep = representation;

struct TauCurveArgs {
  std::string input, config, out = "tau_curve", camera = "left";
  bool simulate = false;
  double speed = 0.3;
  std::vector<double> at_s;
  double tau_min_ms = 0.0, tau_max_ms = 0.0;  // 0 = from the configuration
  int count = 40;
  int images = 5;
  InputFlags input_flags;
};

/// Events of one camera in time order, from an input or the built-in simulator.
class EventFeed {
 public:
  EventFeed(const TauCurveArgs& a, const io::SourceOptions& source) : right_(a.camera == "right") {
    if (a.simulate) {
      rep::MovingTextureOptions o;
      o.vx_px_per_ms = a.speed;
      o.vy_px_per_ms = a.speed / 3.0;
      o.duration_ms = 1000.0 * (*std::max_element(a.at_s.begin(), a.at_s.end())) + 1.0;
      width_ = o.width;
      height_ = o.height;
      pending_ = rep::generate_moving_texture(o);
      return;
    }
    source_ = io::open_event_source(a.input, source);
    const auto info = source_->info();
    warn_about_input(info);
    if (info.width <= 0 || info.height <= 0)
      throw InputError(a.input + ": the input does not state the sensor size");
    if (right_ && !info.has_right) throw InputError(a.input + ": no right camera in the input");
    width_ = info.width;
    height_ = info.height;
    t_begin_ = info.t_begin_ns;
  }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] TimeNs t_begin() const { return t_begin_; }

  /// Feeds every event with t <= t_ns into ts; false when the input ended before t_ns.
  bool feed_until(TimeNs t_ns, rep::TimeSurface& ts) {
    for (;;) {
      while (pos_ < pending_.size() && pending_[pos_].t_ns <= t_ns) ts.update(pending_[pos_++]);
      if (pos_ < pending_.size()) return true;
      if (!source_) return false;
      auto packet = source_->next();
      if (!packet) {
        source_.reset();
        return false;
      }
      pending_ = right_ ? std::move(packet->right) : std::move(packet->left);
      pos_ = 0;
    }
  }

 private:
  bool right_;
  std::unique_ptr<io::EventSource> source_;
  EventArray pending_;
  std::size_t pos_ = 0;
  int width_ = 0, height_ = 0;
  TimeNs t_begin_ = 0;
};

viz::Panel panel(const std::string& title, const std::string& ylabel,
                 const std::vector<rep::TauCurvePoint>& curve,
                 double (*get)(const rep::MetricResult&), double bo_tau) {
  viz::Panel p;
  p.title = title;
  p.xlabel = "tau [ms]";
  p.ylabel = ylabel;
  p.log_x = true;
  p.vlines = {bo_tau};
  viz::Series s;
  s.label = "sweep";
  for (const auto& c : curve) {
    s.x.push_back(c.tau_ms);
    s.y.push_back(get(c.metric));
  }
  p.series.push_back(s);
  return p;
}

void run_tau_curve(const TauCurveArgs& a) {
  if (a.at_s.empty()) throw InputError("tau-curve: --at needs at least one time");
  if (!a.simulate && a.input.empty()) throw InputError("tau-curve: give --input or --simulate");
  pipeline::Config config;
  if (!a.config.empty()) io::load_yaml_file(a.config, config);
  apply_input_flags(a.input_flags, config.input);
  rep::RepresentationOptions ro = config.representation;
  if (a.tau_min_ms > 0) ro.tau.tau_min_ms = a.tau_min_ms;
  if (a.tau_max_ms > 0) ro.tau.tau_max_ms = a.tau_max_ms;
  rep::validate(ro);
  std::vector<double> times = a.at_s;
  std::sort(times.begin(), times.end());

  EventFeed feed(a, config.input);
  rep::TimeSurface ts(feed.width(), feed.height(), ro.time_surface);
  std::filesystem::create_directories(a.out);
  std::ofstream csv(a.out + "/tau_curve.csv");
  std::ofstream bo_csv(a.out + "/bo.csv");
  if (!csv || !bo_csv) throw InputError(a.out + ": cannot write the CSV files");
  csv << "t_s,tau_ms,m,entropy_bits,mean_gradient,mean_coherence,energy,valid_pixels\n";
  bo_csv << "t_s,bo_tau_ms,bo_m,bo_evaluations,sweep_argmax_tau_ms,sweep_max_m\n";
  const auto taus = rep::log_spaced(ro.tau.tau_min_ms, ro.tau.tau_max_ms, a.count);
  const rep::BayesOpt1D bo(ro.tau.bayes_opt, ro.tau.tau_min_ms, ro.tau.tau_max_ms);
  rep::TauEvaluator evaluator(ro.metric);

  for (double t_s : times) {
    const TimeNs t_ref = feed.t_begin() + from_seconds(t_s);
    if (!feed.feed_until(t_ref, ts))
      std::cerr << fmt::format("tau-curve: input ends before {:.3f} s; using what arrived\n", t_s);
    const auto curve = rep::sweep_tau(ts, t_ref, taus, ro.metric);
    const auto est = bo.maximise([&](double tau) { return evaluator(ts, t_ref, tau); });
    const auto best = rep::argmax_m(curve);
    for (const auto& c : curve)
      csv << fmt::format("{:.6f},{:.6f},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{}\n", t_s, c.tau_ms,
                         c.metric.m, c.metric.entropy_bits, c.metric.mean_gradient,
                         c.metric.mean_coherence, c.metric.energy, c.metric.valid_pixels);
    bo_csv << fmt::format("{:.6f},{:.6f},{:.9g},{},{:.6f},{:.9g}\n", t_s, est.tau_ms, est.m,
                          est.evaluations, curve[best].tau_ms, curve[best].metric.m);

    // Fig. 2 panels; the M panel also shows the BO surrogate and its evaluations.
    std::vector<viz::Panel> panels = {
        panel(
            "structure-aware metric M(tau)", "M", curve,
            [](const rep::MetricResult& r) { return r.m; }, est.tau_ms),
        panel(
            "entropy", "bits", curve, [](const rep::MetricResult& r) { return r.entropy_bits; },
            est.tau_ms),
        panel(
            "mean gradient on R", "|grad I|", curve,
            [](const rep::MetricResult& r) { return r.mean_gradient; }, est.tau_ms),
        panel(
            "mean coherence on R", "C", curve,
            [](const rep::MetricResult& r) { return r.mean_coherence; }, est.tau_ms)};
    viz::Series mean;
    mean.label = "BO posterior mean";
    mean.x = est.grid_taus_ms;
    mean.y = est.posterior_mean;
    mean.thickness = 1;
    viz::Series evals;
    evals.label = fmt::format("BO evaluations ({}), tau* = {:.2f} ms", est.evaluations, est.tau_ms);
    evals.x = est.taus_ms;
    evals.y = est.values;
    evals.line = false;
    evals.markers = true;
    panels[0].series.push_back(mean);
    panels[0].series.push_back(evals);
    const std::string stem = fmt::format("{}/t{:.3f}s", a.out, t_s);
    viz::save_png(stem + "_fig2.png", panels, 2);

    // Time surfaces at a few tau (log-spaced) and at the BO estimate.
    auto ts_taus = rep::log_spaced(ro.tau.tau_min_ms, ro.tau.tau_max_ms, std::max(1, a.images));
    ts_taus.push_back(est.tau_ms);
    for (std::size_t i = 0; i < ts_taus.size(); ++i) {
      const std::string name = fmt::format("{}_ts_tau{:.2f}ms{}.png", stem, ts_taus[i],
                                           i + 1 == ts_taus.size() ? "_bo" : "");
      if (!cv::imwrite(name, ts.render(t_ref, ts_taus[i])))
        throw InputError(name + ": cannot write the image");
    }
    std::cout << fmt::format(
        "t = {:.3f} s: BO tau* = {:.3f} ms (M = {:.5g}, {} evaluations); sweep argmax {:.3f} ms "
        "(M = {:.5g}); {} pixels fired\n",
        t_s, est.tau_ms, est.m, est.evaluations, curve[best].tau_ms, curve[best].metric.m,
        ts.fired_pixels());
  }
  std::cout << "wrote " << a.out << "/tau_curve.csv, bo.csv, *_fig2.png, *_ts_*.png\n";
}

}  // namespace

void add_tau_curve_command(CLI::App& app) {
  auto a = std::make_shared<TauCurveArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tau-curve",
      "Sweep the time-surface decay tau at given times of an input and write M(tau), entropy, "
      "mean gradient and mean coherence (CSV and the paper's Fig. 2 as PNG) with the BO estimate "
      "marked, plus time-surface images.");
  cmd->add_option("--input,-i", a->input,
                  "Event input (ROS1 bag, rosbag2, ECD folder, HDF5, Prophesee RAW, AEDAT4)");
  add_input_flags(*cmd, a->input_flags);
  cmd->add_flag("--simulate", a->simulate,
                "Use the built-in moving-texture stream instead of --input");
  cmd->add_option("--speed", a->speed, "Texture speed for --simulate [px/ms]")
      ->check(CLI::Range(0.01, 20.0));
  cmd->add_option("--at", a->at_s, "Times [s] from the start of the input, e.g. --at 1,2.5")
      ->delimiter(',')
      ->required();
  cmd->add_option("--out,-o", a->out, "Output folder");
  cmd->add_option("--config,-c", a->config, "YAML configuration (input and representation)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--camera", a->camera, "Camera whose events are used")
      ->check(CLI::IsMember({"left", "right"}));
  cmd->add_option("--tau-min", a->tau_min_ms, "Lowest tau [ms] (default: configuration)");
  cmd->add_option("--tau-max", a->tau_max_ms, "Highest tau [ms] (default: configuration)");
  cmd->add_option("--count", a->count, "Sweep points (log-spaced)")->check(CLI::Range(2, 2000));
  cmd->add_option("--images", a->images, "Time-surface images per time (plus the BO one)")
      ->check(CLI::Range(0, 50));
  cmd->callback([a] { run_tau_curve(*a); });
}

}  // namespace aquaev::app
