#include "aquaev/sim/ideal_run.hpp"

#include "aquaev/backend/estimator.hpp"
#include "aquaev/eval/metrics.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev::sim {

IdealRunResult run_backend_on_ideal_tracks(const Scenario& scenario,
                                           const backend::BackendOptions& options,
                                           const IdealTrackOptions& tracks) {
  Simulator sim(scenario);
  IdealTracker tracker(sim, tracks);
  backend::Estimator est(sim.rig(), options);
  eval::Trajectory estimate, gt;
  IdealRunResult r;
  while (auto p = sim.next_packet()) {
    const auto res = est.add_frame(tracker.track(p->t_ref_ns), p->imu);
    ++r.frames;
    gt.push_back(sim.pose_at(p->t_ref_ns));
    if (!res.pose_valid) continue;
    PoseStamped pose;
    pose.t_ns = res.t_ns;
    pose.p_w_b = res.T_w_b.translation();
    pose.q_w_b = Eigen::Quaterniond(res.T_w_b.linear()).normalized();
    estimate.push_back(pose);
  }
  r.path_m = eval::path_length(gt);
  r.poses = static_cast<int>(estimate.size());
  r.reinitialisations = est.stats().reinitialisations;
  if (estimate.size() >= 3) r.ate_rmse_m = eval::compute_ate(gt, estimate, {}).stats.rmse;
  return r;
}

}  // namespace aquaev::sim
