// Filter plugin `gatekeeper`: commit-if-safe baseline (in the spirit of gatekeeper /
// backup-trajectory "commit" schemes).
//
// It keeps the last committed trajectory: "the planner's command v_in held for nominal_s,
// then the backup policy for horizon_s", predicted (prediction.hpp, nominal, no
// disturbance) from the estimate at the tick it was committed. Every tick it predicts a new
// candidate of the same shape from x_hat with the current v_in and commits it only if it is
// safe over its whole length: the point-cloud barrier h = distance to the nearest sensed
// point - (r + hard_margin_m) is >= 0 at every sample and the end state is in S_b
// (h_b >= 0). Then v_safe = v_in. Otherwise it keeps following the committed trajectory:
// v_safe = v_c(tau) + track_gain (p_c(tau) - p_hat), with tau the time since the commit,
// v_c the command the prediction used at tau (v_in of the commit, then v_b) and p_c the
// predicted position (linear between samples); yaw rate = v_c's. Past the end of the
// committed trajectory (or before any commit) it applies the backup v_b(x_hat).
// The committed trajectory is re-checked against the current cloud each tick only for the
// diagnostics (a new scan may show it unsafe: the scheme then has no better option).
//
// Params (key, unit, default):
//  nominal_s      s     0.5   how long the candidate follows v_in (the "horizon slice")
//  horizon_s      s     1.5   backup part of every candidate
//  step_s         s     0     prediction step; 0 = the host's control_dt
//  hard_margin_m  m     0.2   hard margin in h
//  track_gain     1/s   1.0   position feedback while following the committed trajectory
//  traj_every     -     10    write the committed trajectory every N ticks (0 = never)
//  model          -     {}    JSON merge patch on the plant's params for the prediction model
// Diagnostics: h_T = min h over the remaining committed trajectory (after a commit: the new
// one), with h_T < 0 if its end state is outside S_b; lambda = 1 - |v_safe - v_in| / |v_in|
// clipped to [0, 1]; backup_active = 1 when the candidate was rejected.
#ifndef CAVERN_FILTERS_GATEKEEPER_HPP
#define CAVERN_FILTERS_GATEKEEPER_HPP

#include "../backup/prediction.hpp"

namespace cavern::filters {

class Gatekeeper {
 public:
  struct Params {
    double nominal_s = 0.5;
    double horizon_s = 1.5;
    double step_s = 0.0;
    double hard_margin_m = 0.2;
    double track_gain = 1.0;
    int traj_every = 10;
    Json model = Json::object();
  };
  static const ParamTable<Params>& param_table();

  Gatekeeper(const Params& p, const cavern_host* host);
  Gatekeeper(const Params& p, Predictor pred, double control_dt);

  void filter(const cavern_filter_input& in, cavern_filter_output& out);

  bool committed_this_tick() const { return committed_now_; }
  const NominalTrajectory& committed() const { return committed_; }

 private:
  // min h over samples k0..steps of a trajectory (+ the S_b term).
  double barrier(const NominalTrajectory& t, size_t k0, const cavern_obstacles* obs) const;
  void write_traj(cavern_filter_output& out) const;

  Params p_;
  Predictor pred_;
  double control_dt_ = 0.01;
  double h_ = 0.01;
  NominalTrajectory committed_, candidate_;
  mutable std::vector<std::pair<double, size_t>> chunks_;  // min_cloud_barrier scratch
  bool has_commit_ = false;
  bool committed_now_ = false;
  double t_commit_ = 0;
  long tick_ = 0;
};

}  // namespace cavern::filters

#endif
