#include "backup_filter.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cavern::filters {

const ParamTable<BackupParams>& BackupFilter::param_table() {
  using P = BackupParams;
  static const ParamTable<P> t = [] {
    ParamTable<P> tt{
        number("horizon_s", &P::horizon_s, "s", "backup horizon T", Range{0.0, 10.0, true, false}),
        number("step_s", &P::step_s, "s", "integration step; 0 = the host's control_dt",
               between(0.0, 0.1)),
        number("hard_margin_m", &P::hard_margin_m, "m",
               "hard margin added to the collision radius in h", non_negative()),
        number("delta_m", &P::delta_m, "m", "Delta_m of Eq. 23 (soft - hard margin)", positive()),
        boolean("robust", &P::robust, "interval-robust backup flow (§III)"),
        string("mode", &P::mode,
               "paper: Eq. 22-23; sound: the held v_safe then the backup must be safe "
               "(lambda bisection)",
               {"paper", "sound"}),
        object("model", &P::model,
               "JSON merge patch on the plant's params for the prediction model ({} = plant)"),
        integer("traj_every", &P::traj_every, "ticks",
                "write the backup trajectory every N ticks (0 = never)", between(0, 1e6)),
        number("backup_set_scale", &P::backup_set_scale, "m",
               "H_b = scale * h_b when the end state is outside S_b", positive()),
        number("other_state_rel_bound", &P::other_state_rel_bound, "",
               "robust: initial half-width of non-kinematic states, relative to |x_i|",
               between(0.0, 1.0)),
        integer("bisection_steps", &P::bisection_steps, "", "sound: halvings of lambda",
                between(0, 30)),
        number("sound_tolerance_m", &P::sound_tolerance_m, "m",
               "sound: accepted trajectories have h_T >= this (the reserve against what new "
               "scans bring, e.g. range noise)",
               non_negative()),
        string("sound_fallback", &P::sound_fallback,
               "sound, when even lambda = 0 is rejected: committed (follow the tail of the "
               "last accepted trajectory while it is the better certificate) or backup (the "
               "backup from x_hat)",
               {"committed", "backup"}),
        string("sound_lambda_start", &P::sound_lambda_start,
               "sound: the first candidate and top of the bisection: paper (Eq. 23 on the "
               "backup's h_T) or reserve (Eq. 23 on h_T - sound_tolerance_m)",
               {"paper", "reserve"}),
        integer("interval_substeps", &P::interval_substeps, "",
                "robust: enclosure steps per integration step", between(1, 64)),
        string("robust_backup_set", &P::robust_backup_set,
               "robust: check h_b on the nominal end state or (box) over the final box",
               {"nominal", "box"}),
        string("horizon_end", &P::horizon_end,
               "fixed: the trajectory lasts horizon_s; settled: it ends once the nominal "
               "state has h_b >= settled_h_b (at most horizon_s)",
               {"fixed", "settled"}),
        number("settled_h_b", &P::settled_h_b, "", "horizon_end settled: h_b level that ends it",
               between(0.0, 1.0)),
        string("tube", &P::tube,
               "robust: interval (rigorous, open loop) or sampled (closed-loop runs from 8 "
               "disturbance and estimate corners; a heuristic, not an enclosure)",
               {"interval", "sampled"}),
        number("force_observer_s", &P::force_observer_s, "s",
               "> 0: nominal predictions carry the external force estimated over this window "
               "(0 = off; nominal only)",
               between(0.0, 10.0)),
        string("force_observer_use", &P::force_observer_use,
               "min: the lower h_T of the predictions with and without the estimated force; "
               "estimate: the one with it only",
               {"min", "estimate"}),
        boolean("push_candidate", &P::push_candidate,
                "nominal only: also predict each candidate under the force box's corner along "
                "the velocity and keep the lowest h_T"),
        string("push_shape", &P::push_shape,
               "push_candidate's force: corner (the box corner from the start of the stop) or "
               "turn (the observed force turning towards it with push_tau_s)",
               {"corner", "turn"}),
        number("push_tau_s", &P::push_tau_s, "s",
               "push_shape turn: the force's correlation time (the scenario's correlation_s)",
               positive()),
        number("rate_lookahead_s", &P::rate_lookahead_s, "s",
               "> 0: Eq. 23 on h_T extrapolated this far ahead at the rate it fell over "
               "rate_window_s (0 = the paper's law)",
               between(0.0, 5.0)),
        number("rate_window_s", &P::rate_window_s, "s",
               "rate_lookahead_s: the window over which h_T's rate is taken", between(0.0, 5.0)),
        number("flown_margin_per_m", &P::flown_margin_per_m, "m/m",
               "> 0: the hard margin at each trajectory step grows by this much per metre the "
               "trajectory has flown to it faster than flown_margin_above_mps (0 = off; "
               "nominal only)",
               between(0.0, 1.0)),
        number("flown_margin_above_mps", &P::flown_margin_above_mps, "m/s",
               "flown_margin_per_m: only the steps flown faster than this count (a hover's "
               "drift and a slow retreat add nothing)",
               between(0.0, 10.0)),
        number("sound_min_speed_mps", &P::sound_min_speed_mps, "m/s",
               "sound: when the accepted v_safe is slower than this and the command faster, "
               "also try the blend at this speed and take it if its trajectory is accepted "
               "(0 = off)",
               between(0.0, 10.0)),
    };
    return tt;
  }();
  return t;
}

namespace {

Predictor make_predictor(const BackupParams& p, const cavern_host* host) {
  if (!host) throw std::runtime_error("backup filter needs a host");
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

BackupFilter::BackupFilter(const Params& p, const cavern_host* host)
    : p_(p),
      pred_(make_predictor(p, host)),
      unc_(host->uncertainty),
      control_dt_(host->control_dt_s) {
  init();
}

BackupFilter::BackupFilter(const Params& p, Predictor pred, const cavern_uncertainty& unc,
                           double control_dt)
    : p_(p), pred_(std::move(pred)), unc_(unc), control_dt_(control_dt) {
  init();
}

void BackupFilter::init() {
  if (!(control_dt_ > 0)) throw std::runtime_error("backup filter: control_dt must be > 0");
  h_ = p_.step_s > 0 ? p_.step_s : control_dt_;
  sound_ = p_.mode == "sound";
  commit_ = sound_ && p_.sound_fallback == "committed";
  reserve_start_ = sound_ && p_.sound_lambda_start == "reserve";
  settled_end_ = p_.horizon_end == "settled";
  const size_t n = pred_.n();
  icfg_.halfwidth.assign(n, 0.0);
  icfg_.max_force_n = unc_.max_force_n;
  icfg_.faces = pred_.self_dependent(p_.horizon_s + control_dt_);
  icfg_.substeps = p_.interval_substeps;
  sampled_ = p_.robust && p_.tube == "sampled";
  observe_ = p_.force_observer_s > 0;
  observe_min_ = p_.force_observer_use == "min";
  push_turn_ = p_.push_shape == "turn";
  if (p_.rate_lookahead_s > 0) {
    const long m = std::lround(p_.rate_window_s / control_dt_);
    if (m < 1) throw ParamError("/rate_window_s: must be at least one control period");
    rate_hist_.assign(static_cast<size_t>(m), NAN);
  }
  if (p_.push_candidate && p_.robust)
    throw ParamError("/push_candidate: only for the nominal prediction (robust: false)");
  if (p_.push_shape != "corner" && !p_.push_candidate)
    throw ParamError("/push_shape: needs push_candidate: true");
  if (p_.push_candidate && !pred_.position_rate_is_velocity())
    throw ParamError("/push_candidate: the vehicle's position rate is not its velocity x[3..5]");
  if (p_.sound_min_speed_mps > 0 && !sound_)
    throw ParamError("/sound_min_speed_mps: only for mode \"sound\"");
  if (p_.flown_margin_per_m > 0 && p_.robust)
    throw ParamError("/flown_margin_per_m: only for the nominal prediction (robust: false)");
  if (observe_) {
    if (p_.robust)
      throw ParamError("/force_observer_s: only for the nominal prediction (robust: false)");
    observer_ = ForceObserver(pred_, p_.force_observer_s, control_dt_, unc_.max_force_n);
  }
  if (sampled_) {
    const std::vector<double> drift = pred_.drift_directions(std::min(0.5, p_.horizon_s), h_);
    double scale = 0;
    for (double g : drift) scale = std::max(scale, std::fabs(g));
    corner_force_.assign(8 * 3, 0.0);
    corner_sign_.assign(8 * n, 0.0);
    for (int c = 0; c < 8; ++c) {
      const double s[3] = {(c & 1) ? 1.0 : -1.0, (c & 2) ? 1.0 : -1.0, (c & 4) ? 1.0 : -1.0};
      for (int a = 0; a < 3; ++a) corner_force_[c * 3 + a] = s[a] * unc_.max_force_n;
      for (size_t i = 0; i < n; ++i) {
        const double* g = &drift[i * 3];
        const double along = s[0] * g[0] + s[1] * g[1] + s[2] * g[2];
        if (pred_.roles()[i] != StateRole::kPosition && std::fabs(along) > 1e-6 * scale)
          corner_sign_[c * n + i] = along > 0 ? 1.0 : -1.0;
      }
    }
  }
}

void BackupFilter::sampled_tube(const double* x_hat, const double* v_hold, double t_hold,
                                Work& w) const {
  const size_t n = pred_.n(), steps = w.nom.steps;
  const double dur = static_cast<double>(steps) * h_;
  w.samples.resize(8);
  double x0[CAVERN_MAX_STATE];
  for (int c = 0; c < 8; ++c) {
    for (size_t i = 0; i < n; ++i) x0[i] = x_hat[i] + corner_sign_[c * n + i] * icfg_.halfwidth[i];
    pred_.integrate(x0, v_hold, t_hold, dur, h_, w.samples[c], &corner_force_[c * 3]);
  }
  IntervalFlow& f = w.ivl;
  f.point_box.assign((steps + 1) * 6, 0.0);
  f.seg_box.assign(steps * 6, 0.0);
  f.steps = steps;
  double h_b = pred_.backup_set(w.nom.final_state());
  const double pos = unc_.position_m;
  for (size_t k = 0; k <= steps; ++k) {
    double* b = &f.point_box[k * 6];
    for (int a = 0; a < 3; ++a) b[a] = b[3 + a] = w.nom.state(k)[a];
    for (const auto& s : w.samples)
      for (int a = 0; a < 3; ++a) {
        b[a] = std::min(b[a], s.state(k)[a]);
        b[3 + a] = std::max(b[3 + a], s.state(k)[a]);
      }
    for (int a = 0; a < 3; ++a) {
      b[a] -= pos;
      b[3 + a] += pos;
    }
  }
  for (size_t k = 0; k < steps; ++k) {
    double pad[3] = {0, 0, 0};
    auto grow = [&](const NominalTrajectory& t) {
      for (int a = 0; a < 3; ++a)
        pad[a] = std::max(pad[a], h_ * std::fabs(t.state(k + 1)[3 + a] - t.state(k)[3 + a]) / 8);
    };
    grow(w.nom);
    for (const auto& s : w.samples) grow(s);
    const double* b0 = &f.point_box[k * 6];
    const double* b1 = &f.point_box[(k + 1) * 6];
    double* sb = &f.seg_box[k * 6];
    for (int a = 0; a < 3; ++a) {
      sb[a] = std::min(b0[a], b1[a]) - pad[a];
      sb[3 + a] = std::max(b0[3 + a], b1[3 + a]) + pad[a];
    }
  }
  if (p_.robust_backup_set == "box")  // else evaluate() reads the nominal end state's h_b
    for (const auto& s : w.samples) h_b = std::min(h_b, pred_.backup_set(s.final_state()));
  f.h_b_lower = h_b;
  f.h_b_provided = true;
  f.ok = true;
}

BackupFilter::Evaluation BackupFilter::evaluate(const double* x_hat, const double* v_hold,
                                                double t_hold, const cavern_obstacles* obs,
                                                bool exact_steps) {
  Evaluation e = evaluate_observed(x_hat, v_hold, t_hold, obs, exact_steps);
  double push[3], u[3];
  if (!p_.push_candidate || !push_force(x_hat, push, u)) return e;
  // the push lasts as long as the stop just predicted without it: until its velocity along
  // the estimate's has fallen to kPushMinSpeed (held on, a constant force would drift every
  // hover into the nearest wall)
  const NominalTrajectory& nom = scratch_.nom;
  size_t push_steps = nom.steps;
  for (size_t k = 0; k < nom.steps; ++k) {
    const double* xk = nom.state(k);
    if (xk[3] * u[0] + xk[4] * u[1] + xk[5] * u[2] <= kPushMinSpeed) {
      push_steps = k;
      break;
    }
  }
  if (push_turn_) turn_schedule(u, push_steps);
  const Evaluation ep = evaluate_once(x_hat, v_hold, t_hold, obs, exact_steps,
                                      push_turn_ ? push_schedule_.data() : push, push_work_,
                                      push_steps, push_turn_ ? 3 : 0);
  if (ep.h_T < e.h_T) {
    std::swap(scratch_, push_work_);
    return ep;
  }
  return e;
}

bool BackupFilter::push_force(const double* x_hat, double* f, double* u) const {
  const double* v = x_hat + 3;
  const double speed = std::hypot(v[0], v[1], v[2]);
  if (!(speed >= kPushMinSpeed) || unc_.max_force_n <= 0) return false;
  for (int a = 0; a < 3; ++a) {
    f[a] = std::fabs(v[a]) >= kPushMinShare * speed ? std::copysign(unc_.max_force_n, v[a]) : 0.0;
    u[a] = v[a] / speed;
  }
  return true;
}

void BackupFilter::turn_schedule(const double* u, size_t steps) {
  static constexpr double kZero[3] = {0, 0, 0};
  const double* d0 = observe_ ? observer_.force() : kZero;
  const double bound = unc_.max_force_n;
  double w[3];
  for (int a = 0; a < 3; ++a) w[a] = std::clamp(u[a] / kPushMinShare, -1.0, 1.0);
  push_schedule_.resize(3 * std::max<size_t>(steps, 1));
  for (size_t k = 0; k < steps; ++k) {
    const double t = (static_cast<double>(k) + 0.5) * h_;  // the step's midpoint
    const double decay = std::exp(-t / p_.push_tau_s);
    const double spread = bound * std::sqrt(1.0 - decay * decay);
    for (int a = 0; a < 3; ++a)
      push_schedule_[3 * k + a] = std::clamp(d0[a] * decay + w[a] * spread, -bound, bound);
  }
}

BackupFilter::Evaluation BackupFilter::evaluate_observed(const double* x_hat, const double* v_hold,
                                                         double t_hold, const cavern_obstacles* obs,
                                                         bool exact_steps) {
  const double* d = observe_ ? observer_.force() : nullptr;
  if (!d || (d[0] == 0 && d[1] == 0 && d[2] == 0))
    return evaluate_once(x_hat, v_hold, t_hold, obs, exact_steps, nullptr, scratch_);
  // The observed force and none: the lower h_T wins, so the observer never makes a
  // prediction more optimistic than the nominal one (a lagging estimate of a force that has
  // turned since can point away from the wall).
  const Evaluation e1 = evaluate_once(x_hat, v_hold, t_hold, obs, exact_steps, d, scratch_);
  if (!observe_min_) return e1;
  const Evaluation e0 = evaluate_once(x_hat, v_hold, t_hold, obs, exact_steps, nullptr, alt_);
  if (e0.h_T < e1.h_T) {
    std::swap(scratch_, alt_);
    return e0;
  }
  return e1;
}

BackupFilter::Evaluation BackupFilter::evaluate_once(const double* x_hat, const double* v_hold,
                                                     double t_hold, const cavern_obstacles* obs,
                                                     bool exact_steps, const double* force, Work& w,
                                                     size_t force_steps, size_t force_stride) {
  ++flows_;
  const double inflate = pred_.radius() + p_.hard_margin_m;
  const double duration = (v_hold ? t_hold : 0.0) + p_.horizon_s;
  pred_.integrate(x_hat, v_hold, t_hold, duration, h_, w.nom, force, force_steps, force_stride);
  if (settled_end_) {
    // The first step after the held part whose nominal state has settled ends the trajectory.
    const size_t hold = v_hold ? steps_for(t_hold, h_) : 0;
    for (size_t k = std::min(hold, w.nom.steps); k < w.nom.steps; ++k)
      if (pred_.backup_set(w.nom.state(k)) >= p_.settled_h_b) {
        w.nom.steps = k;
        break;
      }
  }
  const size_t steps = w.nom.steps;
  Evaluation ev;
  w.h.assign(steps + 1, INFINITY);
  if (!p_.robust) {
    ev.ok = true;
    const double* extra = flown_extra(w.nom, 0, w.extra);
    if (exact_steps) {
      for (size_t k = 0; k <= steps; ++k) {
        w.h[k] = cloud_barrier(obs, w.nom.state(k), inflate + (extra ? extra[k] : 0.0));
        ev.h_min = std::min(ev.h_min, w.h[k]);
      }
    } else {
      ev.h_min = min_cloud_barrier(obs, w.nom, 0, inflate, w.chunks, w.h.data(), extra);
    }
    ev.h_b = pred_.backup_set(w.nom.final_state());
  } else {
    const size_t n = pred_.n();
    const auto& roles = pred_.roles();
    for (size_t i = 0; i < n; ++i) {
      double b = 0;
      switch (roles[i]) {
        case StateRole::kPosition:
          b = unc_.position_m;
          break;
        case StateRole::kVelocity:
          b = unc_.velocity_mps;
          break;
        case StateRole::kAttitude:
          b = unc_.attitude_rad;
          break;
        case StateRole::kRate:
          b = unc_.rate_radps;
          break;
        case StateRole::kOther:
          b = p_.other_state_rel_bound * std::fabs(x_hat[i]);
          break;
      }
      icfg_.halfwidth[i] = b;
    }
    if (sampled_)
      sampled_tube(x_hat, v_hold, t_hold, w);
    else
      integrate_interval(pred_, w.nom, x_hat, icfg_, w.ivl);
    ev.ok = w.ivl.ok;
    if (ev.ok) {
      ev.h_min = tube_min(obs, w.ivl, 0, inflate, exact_steps, w.chunks, w.h.data());
      ev.h_b = (p_.robust_backup_set == "box" && w.ivl.h_b_provided)
                   ? w.ivl.h_b_lower
                   : pred_.backup_set(w.nom.final_state());
    }
  }
  ev.h_T = ev.ok ? with_backup_set(ev.h_min, ev.h_b) : -INFINITY;
  w.ev = ev;
  return ev;
}

const double* BackupFilter::flown_extra(const NominalTrajectory& nom, size_t k0,
                                        std::vector<double>& out) const {
  if (!(p_.flown_margin_per_m > 0)) return nullptr;
  flown_margin(nom, k0, p_.flown_margin_per_m, p_.flown_margin_above_mps, out);
  return out.data();
}

double BackupFilter::with_backup_set(double h_min, double h_b) const {
  const double hb_term = h_b >= 0 ? INFINITY : std::min(p_.backup_set_scale * h_b, -1e-12);
  return std::min(h_min, hb_term);
}

double BackupFilter::tube_min(const cavern_obstacles* obs, const IntervalFlow& f, size_t k0,
                              double inflate, bool exact_steps,
                              std::vector<std::pair<double, size_t>>& chunks, double* h) const {
  // Segment boxes, chunked (see the header): a chunk's hull distance is a lower bound of
  // each of its segments'. Chunks are visited by increasing hull distance; one that cannot
  // lower the minimum any more is not refined, so the minimum is the same as with every
  // chunk refined. Its per-step values then keep the hull's bound, unless exact_steps asks.
  constexpr size_t kChunk = 8;
  const size_t steps = f.steps;
  const double enough = 3.0 * p_.delta_m;
  double h_min = INFINITY;
  chunks.clear();
  for (size_t c = k0; c < steps; c += kChunk) {
    const size_t e = std::min(steps, c + kChunk);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t k = c; k < e; ++k)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], f.seg_box[k * 6 + a]);
        hi[a] = std::max(hi[a], f.seg_box[k * 6 + 3 + a]);
      }
    const double hc = box_barrier(obs, lo, hi, inflate);
    chunks.push_back({std::isnan(hc) ? -INFINITY : hc, c});  // NaN: always refined
  }
  std::sort(chunks.begin(), chunks.end());
  for (const auto& [hc, c] : chunks) {
    const size_t e = std::min(steps, c + kChunk);
    const bool refine = hc < enough && (exact_steps || !(hc >= h_min));
    if (!refine) {
      if (h)
        for (size_t k = c; k <= e; ++k) h[k] = std::min(h[k], hc);
      if (hc >= enough) h_min = std::min(h_min, hc);
      continue;
    }
    for (size_t k = c; k < e; ++k) {
      const double hs = box_barrier(obs, &f.seg_box[k * 6], &f.seg_box[k * 6 + 3], inflate);
      if (h) {
        h[k] = std::min(h[k], hs);
        h[k + 1] = std::min(h[k + 1], hs);
      }
      h_min = std::min(h_min, hs);
    }
  }
  if (k0 >= steps) {  // no segment left: the point box at k0
    h_min = box_barrier(obs, &f.point_box[k0 * 6], &f.point_box[k0 * 6 + 3], inflate);
    if (h) h[k0] = h_min;
  }
  return h_min;
}

double BackupFilter::committed_tail(double t, const cavern_obstacles* obs, size_t* j) {
  if (!has_commit_) return -INFINITY;
  const NominalTrajectory& nom = committed_.nom;
  const double s = (t - commit_t_) / nom.h;
  if (!(s >= 0)) return -INFINITY;
  *j = static_cast<size_t>(std::llround(s));
  if (*j >= nom.steps) return -INFINITY;  // no command left: the tail has been flown
  const double inflate = pred_.radius() + p_.hard_margin_m;
  double h_min;
  if (!p_.robust)  // the flown margin grown from now, as a new trajectory's
    h_min = min_cloud_barrier(obs, nom, *j, inflate, committed_.chunks, nullptr,
                              flown_extra(nom, *j, committed_.extra));
  else if (committed_.ivl.ok)
    h_min = tube_min(obs, committed_.ivl, *j, inflate, false, committed_.chunks, nullptr);
  else
    return -INFINITY;
  return with_backup_set(h_min, committed_.ev.h_b);
}

double BackupFilter::rate_extrapolated(double h) {
  if (rate_hist_.empty()) return h;
  const size_t m = rate_hist_.size();
  double& slot = rate_hist_[static_cast<size_t>(tick_) % m];  // called once per tick
  const double old = slot;                                    // m ticks ago
  slot = h;
  if (!std::isfinite(old) || !std::isfinite(h)) return h;  // NaN: not yet m ticks
  const double rate = (h - old) / (static_cast<double>(m) * control_dt_);
  return rate < 0 ? h + p_.rate_lookahead_s * rate : h;
}

void BackupFilter::filter(const cavern_filter_input& in, cavern_filter_output& out) {
  if (in.state_dim != pred_.n())
    throw std::runtime_error("backup filter: state_dim differs from the prediction model");
  flows_ = 0;
  pred_.set_obstacles(in.obstacles);
  const double* x = in.x_hat;
  double v_b[4];
  pred_.backup_velocity(x, v_b);
  if (observe_) observer_.estimate(in.t, x);

  // The paper's law from the pure backup trajectory.
  // Per-step barrier values are only read when this tick's trajectory is written (when the
  // filter's traj_every and the host's request coincide).
  const bool exact =
      p_.traj_every > 0 && tick_ % p_.traj_every == 0 && out.traj && out.traj_capacity > 0;
  Evaluation ev = evaluate(x, nullptr, 0.0, in.obstacles, exact);
  std::swap(best_, scratch_);
  // The sound law's reserve start shifts h_T by the reserve (h_T - 0.0 is h_T, bit for bit).
  const double shift = reserve_start_ ? p_.sound_tolerance_m : 0.0;
  double lambda = blend_lambda(rate_extrapolated(ev.h_T) - shift, p_.delta_m);

  if (sound_) {
    double v[4];
    auto candidate = [&](double l) {
      blend(l, in.v_in, v_b, v);
      return evaluate(x, v, control_dt_, in.obstacles, exact);
    };
    const double tol = p_.sound_tolerance_m;
    Evaluation e = candidate(lambda);
    if (e.h_T >= tol) {
      std::swap(best_, scratch_);
      ev = e;
    } else {
      // With the start lambda at 0 (h_T <= 0; with the reserve start h_T <= the reserve) the
      // first candidate was the lambda = 0 one: not evaluated twice (blend_lambda returns
      // +0.0, the same bits as the literal).
      const Evaluation e0 = lambda == 0.0 ? e : candidate(0.0);
      std::swap(best_, scratch_);
      ev = e0;
      double lo = 0.0, hi = lambda;
      if (e0.h_T >= tol) {
        for (int i = 0; i < p_.bisection_steps && hi > 0; ++i) {
          const double mid = 0.5 * (lo + hi);
          Evaluation em = candidate(mid);
          if (em.h_T >= tol) {
            lo = mid;
            ev = em;
            std::swap(best_, scratch_);
          } else {
            hi = mid;
          }
        }
      }
      lambda = lo;
    }
    // sound_min_speed_mps (header): a floor on the speed the sound law lets through, for a
    // trajectory it accepts.
    if (p_.sound_min_speed_mps > 0) {
      const double l = min_speed_lambda(lambda, in.v_in, v_b);
      if (l > lambda) {
        Evaluation em = candidate(l);
        if (em.h_T >= tol) {
          lambda = l;
          ev = em;
          std::swap(best_, scratch_);
          ++min_speed_ticks_;
        }
      }
    }
    // The commitment (header: sound_fallback). An accepted trajectory becomes the committed
    // one; when nothing is accepted, the committed tail, re-checked on this tick's cloud, is
    // followed while it is the better certificate.
    shown_committed_ = false;
    shown_from_ = 0;
    if (commit_) {
      size_t j = 0;
      if (ev.h_T >= tol) {
        std::swap(committed_, best_);
        shown_committed_ = true;
        has_commit_ = true;
        commit_t_ = in.t;
      } else if (const double tail = committed_tail(in.t, in.obstacles, &j); tail > ev.h_T) {
        std::copy_n(committed_.nom.command(j), 4, v_b);
        lambda = 0.0;
        ev.h_T = tail;
        shown_committed_ = true;
        shown_from_ = j;
        ++tail_ticks_;
      }
    }
  }

  blend(lambda, in.v_in, v_b, out.v_safe);
  if (observe_) observer_.record(pred_, in.t, x, out.v_safe);
  out.h_T = std::clamp(ev.h_T, -1e9, 1e9);  // outputs must be finite
  out.lambda = lambda;
  out.backup_active = lambda < 0.5 ? 1 : 0;
  out.traj_count = 0;
  if (p_.traj_every > 0 && tick_ % p_.traj_every == 0) write_traj(out);
  ++tick_;
}

double BackupFilter::min_speed_lambda(double lambda, const double* v_in, const double* v_b) const {
  // The blend w(l) = v_b + l d, d = v_in - v_b, is a line; |w(l)|^2 = min^2 is a quadratic
  // in l, and where |w(lambda)| < min <= |w(1)| its larger root lies in (lambda, 1].
  const double m = p_.sound_min_speed_mps;
  double dd = 0, bd = 0, bb = 0, aa = 0, ww = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = v_in[i] - v_b[i];
    const double w = v_b[i] + lambda * d;
    dd += d * d;
    bd += v_b[i] * d;
    bb += v_b[i] * v_b[i];
    aa += v_in[i] * v_in[i];
    ww += w * w;
  }
  if (!(ww < m * m) || !(aa > m * m) || !(dd > 0)) return lambda;
  const double disc = bd * bd - dd * (bb - m * m);
  if (!(disc >= 0)) return lambda;
  return std::min(1.0, (-bd + std::sqrt(disc)) / dd);
}

void BackupFilter::write_traj(cavern_filter_output& out) const {
  if (!out.traj || out.traj_capacity == 0) return;
  const Work& w = shown();
  const NominalTrajectory& nom = w.nom;
  const size_t total = nom.steps + 1;
  if (nom.x.size() < total * nom.n || shown_from_ >= total) return;
  const size_t stride = (total - shown_from_ + out.traj_capacity - 1) / out.traj_capacity;
  const bool boxes = p_.robust && w.ivl.ok && w.ivl.point_box.size() >= total * 6;
  uint32_t c = 0;
  for (size_t k = shown_from_; k < total && c < out.traj_capacity; k += stride) {
    cavern_traj_sample& s = out.traj[c++];
    s.t = static_cast<double>(k - shown_from_) * nom.h;
    for (int a = 0; a < 3; ++a) {
      s.position[a] = nom.state(k)[a];
      s.box_lo[a] = boxes ? w.ivl.point_box[k * 6 + a] : s.position[a];
      s.box_hi[a] = boxes ? w.ivl.point_box[k * 6 + 3 + a] : s.position[a];
    }
    const double hk = k < w.h.size() ? w.h[k] : NAN;
    s.h = std::isfinite(hk) ? hk : 1e9;
  }
  out.traj_count = c;
}

}  // namespace cavern::filters
