#include "gatekeeper.hpp"

#include <algorithm>
#include <cmath>

#include "../geofence/geofence.hpp"

namespace cavern::filters {

const ParamTable<Gatekeeper::Params>& Gatekeeper::param_table() {
  using P = Params;
  static const ParamTable<P> t{
      number("nominal_s", &P::nominal_s, "s", "how long a candidate follows v_in", non_negative()),
      number("horizon_s", &P::horizon_s, "s", "backup part of every candidate",
             Range{0.0, 10.0, true, false}),
      number("step_s", &P::step_s, "s", "prediction step; 0 = the host's control_dt",
             between(0.0, 0.1)),
      number("hard_margin_m", &P::hard_margin_m, "m", "hard margin in h", non_negative()),
      number("track_gain", &P::track_gain, "1/s",
             "position feedback while following the committed trajectory", non_negative()),
      integer("traj_every", &P::traj_every, "ticks",
              "write the committed trajectory every N ticks (0 = never)", between(0, 1e6)),
      object("model", &P::model,
             "JSON merge patch on the plant's params for the prediction model ({} = plant)"),
  };
  return t;
}

namespace {
Predictor predictor_from_host(const Gatekeeper::Params& p, const cavern_host* host) {
  if (!host) throw std::runtime_error("gatekeeper needs a host");
  cavern_vehicle_ref veh = host->vehicle;
  if (p.model.is_object() && !p.model.empty()) {
    if (!host->make_vehicle) throw ParamError("/model: the host cannot build a patched vehicle");
    char err[512] = {0};
    const std::string patch = p.model.dump();
    if (host->make_vehicle(host->host_ctx, patch.c_str(), &veh, err, sizeof err) != 0)
      throw ParamError(std::string("/model: ") + err);
  }
  return Predictor(VehicleRef(veh), BackupRef(host->backup));
}
}  // namespace

Gatekeeper::Gatekeeper(const Params& p, const cavern_host* host)
    : Gatekeeper(p, predictor_from_host(p, host), host->control_dt_s) {}

Gatekeeper::Gatekeeper(const Params& p, Predictor pred, double control_dt)
    : p_(p), pred_(std::move(pred)), control_dt_(control_dt) {
  if (!(control_dt_ > 0)) throw std::runtime_error("gatekeeper: control_dt must be > 0");
  h_ = p_.step_s > 0 ? p_.step_s : control_dt_;
}

double Gatekeeper::barrier(const NominalTrajectory& t, size_t k0,
                           const cavern_obstacles* obs) const {
  const double inflate = pred_.radius() + p_.hard_margin_m;
  double h = min_cloud_barrier(obs, t, k0, inflate, chunks_);
  if (pred_.backup_set(t.final_state()) < 0) h = std::min(h, -1e-12);
  return h;
}

void Gatekeeper::filter(const cavern_filter_input& in, cavern_filter_output& out) {
  if (in.state_dim != pred_.n())
    throw std::runtime_error("gatekeeper: state_dim differs from the prediction model");
  committed_now_ = false;
  pred_.set_obstacles(in.obstacles);
  pred_.integrate(in.x_hat, in.v_in, p_.nominal_s, p_.nominal_s + p_.horizon_s, h_, candidate_);
  const double hc = barrier(candidate_, 0, in.obstacles);
  double h_report = hc;
  if (hc >= 0) {
    std::swap(committed_, candidate_);
    has_commit_ = true;
    committed_now_ = true;
    t_commit_ = in.t;
    for (int i = 0; i < 4; ++i) out.v_safe[i] = in.v_in[i];
    out.backup_active = 0;
  } else {
    out.backup_active = 1;
    const double tau = in.t - t_commit_;
    const double s = has_commit_ ? tau / committed_.h : INFINITY;
    if (has_commit_ && s >= 0 && s < static_cast<double>(committed_.steps)) {
      const size_t k = static_cast<size_t>(std::floor(s + 1e-9));
      const size_t kk = std::min(k, committed_.steps - 1);
      const double f = std::clamp(s - static_cast<double>(kk), 0.0, 1.0);
      const double* v = committed_.command(kk);
      const double* xa = committed_.state(kk);
      const double* xb = committed_.state(kk + 1);
      for (int c = 0; c < 3; ++c) {
        const double pc = (1 - f) * xa[c] + f * xb[c];
        out.v_safe[c] = v[c] + p_.track_gain * (pc - in.x_hat[c]);
      }
      out.v_safe[3] = v[3];
      h_report = barrier(committed_, kk, in.obstacles);
    } else {
      pred_.backup_velocity(in.x_hat, out.v_safe);
    }
  }
  out.h_T = std::clamp(h_report, -1e9, 1e9);
  out.lambda = intervention_lambda(in.v_in, out.v_safe);
  out.traj_count = 0;
  if (p_.traj_every > 0 && tick_ % p_.traj_every == 0) write_traj(out);
  ++tick_;
}

void Gatekeeper::write_traj(cavern_filter_output& out) const {
  if (!out.traj || out.traj_capacity == 0 || !has_commit_) return;
  const NominalTrajectory& t = committed_;
  const size_t total = t.steps + 1;
  const size_t stride = (total + out.traj_capacity - 1) / out.traj_capacity;
  uint32_t c = 0;
  for (size_t k = 0; k < total && c < out.traj_capacity; k += stride) {
    cavern_traj_sample& s = out.traj[c++];
    s.t = static_cast<double>(k) * t.h;
    for (int a = 0; a < 3; ++a) s.position[a] = s.box_lo[a] = s.box_hi[a] = t.state(k)[a];
    s.h = 0;
  }
  out.traj_count = c;
}

}  // namespace cavern::filters
