#include "aquaev/eval/plot.hpp"

#include <string>
#include <vector>

#include "aquaev/core/time.hpp"

namespace aquaev::eval {

std::vector<viz::Panel> evaluation_panels(const AlignedPair& pair, const AteResult& ate) {
  viz::Panel top;
  top.title = "Top view (estimate aligned: " + to_string(ate.alignment.mode) + ")";
  top.xlabel = "x [m]";
  top.ylabel = "y [m]";
  top.equal_axes = true;
  viz::Series g, e;
  g.label = "ground truth";
  g.thickness = 3;
  e.label = "estimate";
  e.thickness = 1;
  for (const PoseStamped& p : pair.gt) {
    g.x.push_back(p.p_w_b.x());
    g.y.push_back(p.p_w_b.y());
  }
  for (const PoseStamped& p : pair.est) {
    e.x.push_back(p.p_w_b.x());
    e.y.push_back(p.p_w_b.y());
  }
  top.series = {g, e};

  viz::Panel err;
  err.title = "ATE (rmse " + std::to_string(ate.stats.rmse) + " m)";
  err.xlabel = "t - t0 [s]";
  err.ylabel = "error [m]";
  viz::Series s;
  s.label = "translation error";
  s.color = 3;
  s.thickness = 1;
  const TimeNs t0 = ate.stamps_ns.empty() ? 0 : ate.stamps_ns.front();
  for (std::size_t k = 0; k < ate.errors.size(); ++k) {
    s.x.push_back(to_seconds(ate.stamps_ns[k] - t0));
    s.y.push_back(ate.errors[k]);
  }
  viz::Series rmse;
  rmse.label = "rmse";
  rmse.color = 7;
  if (!s.x.empty()) {
    rmse.x = {s.x.front(), s.x.back()};
    rmse.y = {ate.stats.rmse, ate.stats.rmse};
  }
  err.series = {s, rmse};
  return {top, err};
}

void save_evaluation_plot(const std::string& path, const AlignedPair& pair, const AteResult& ate) {
  viz::save_png(path, evaluation_panels(pair, ate), 2, 640, 480);
}

}  // namespace aquaev::eval
