#include "prediction.hpp"

#include <algorithm>
#include <cmath>

namespace cavern::filters {

size_t steps_for(double duration, double h) {
  if (!(duration > 0) || !(h > 0)) return 0;
  const double r = duration / h;
  return static_cast<size_t>(std::ceil(r * (1.0 - 1e-9)));
}

double min_cloud_barrier(const cavern_obstacles* obs, const NominalTrajectory& t, size_t k0,
                         double inflate, std::vector<std::pair<double, size_t>>& chunks, double* h,
                         const double* extra) {
  constexpr size_t kChunk = 8;
  constexpr double kRounding = 1e-9;
  const size_t steps = t.steps;
  const auto grown = [&](size_t k) { return extra ? inflate + extra[k] : inflate; };
  double best = INFINITY;
  chunks.clear();
  for (size_t c = std::min(k0, steps); c <= steps; c += kChunk) {
    const size_t e = std::min(steps, c + kChunk - 1), m = (c + e) / 2;
    const double* pm = t.state(m);
    double r2 = 0;
    for (size_t k = c; k <= e; ++k) {
      const double* pk = t.state(k);
      const double dx = pk[0] - pm[0], dy = pk[1] - pm[1], dz = pk[2] - pm[2];
      r2 = std::max(r2, dx * dx + dy * dy + dz * dz);
    }
    const double hm = cloud_barrier(obs, pm, grown(m));
    if (h) h[m] = hm;
    best = std::min(best, hm);
    chunks.push_back({hm + grown(m) - grown(e) - std::sqrt(r2) - kRounding, c});
  }
  std::sort(chunks.begin(), chunks.end());
  for (const auto& [bound, c] : chunks) {
    const size_t e = std::min(steps, c + kChunk - 1), m = (c + e) / 2;
    const bool skip = !(bound < best);
    for (size_t k = c; k <= e; ++k) {
      if (k == m) continue;
      const double hk = skip ? bound : cloud_barrier(obs, t.state(k), grown(k));
      if (h) h[k] = hk;
      if (!skip) best = std::min(best, hk);
    }
  }
  return best;
}

void flown_margin(const NominalTrajectory& t, size_t k0, double per_m, double above_mps,
                  std::vector<double>& extra) {
  extra.assign(t.steps + 1, 0.0);
  const double above = above_mps * t.h;  // the segment length at that speed
  double s = 0;
  for (size_t k = k0 + 1; k <= t.steps; ++k) {
    const double *a = t.state(k - 1), *b = t.state(k);
    const double d = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                               (b[2] - a[2]) * (b[2] - a[2]));
    if (d > above) s += d;
    extra[k] = per_m * s;
  }
}

namespace {

double kin_component(const cavern_kinematics& k, int which, int axis) {
  switch (which) {
    case 0:
      return k.position[axis];
    case 1:
      return k.velocity[axis];
    case 2:
      return k.rpy[axis];
    default:
      return k.omega[axis];
  }
}

}  // namespace

Predictor::Predictor(VehicleRef vehicle, BackupRef backup)
    : veh_(std::move(vehicle)), bk_(std::move(backup)) {
  const size_t n = veh_.n();
  const size_t m = veh_.m();
  if (n < 6 || n > CAVERN_MAX_STATE) throw std::runtime_error("prediction vehicle: bad state_dim");
  if (m > CAVERN_MAX_INPUT) throw std::runtime_error("prediction vehicle: bad input_dim");
  std::vector<double> x0(n);
  const double origin[3] = {0, 0, 0};
  veh_.hover_state(origin, 0.0, x0.data());
  const cavern_kinematics k0 = veh_.kinematics(x0.data());

  // Roles of the components: perturb each and see which kinematic quantity moves.
  roles_.assign(n, StateRole::kOther);
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> x1 = x0;
    const double eps = 1e-3;
    x1[i] += eps;
    const cavern_kinematics k1 = veh_.kinematics(x1.data());
    int moved = -1, count = 0;
    for (int w = 0; w < 4; ++w)
      for (int a = 0; a < 3; ++a)
        if (std::fabs(kin_component(k1, w, a) - kin_component(k0, w, a)) > 1e-9) {
          if (moved != w) ++count;
          moved = w;
        }
    if (count == 1) roles_[i] = static_cast<StateRole>(moved);
  }
  for (size_t i = 0; i < 3; ++i) {
    if (roles_[i] != StateRole::kPosition || roles_[i + 3] != StateRole::kVelocity)
      throw std::runtime_error("prediction vehicle: x[0..2] must be position and x[3..5] velocity");
  }

  // Probe states: hover, and hover moving with a tilt (where the controller acts).
  std::vector<std::vector<double>> probes{x0};
  {
    std::vector<double> x = x0;
    for (size_t i = 0; i < n; ++i) {
      if (roles_[i] == StateRole::kVelocity) x[i] = 1.0 + 0.5 * static_cast<double>(i % 3);
      if (roles_[i] == StateRole::kAttitude) x[i] = 0.1;
      if (roles_[i] == StateRole::kRate) x[i] = 0.2;
    }
    probes.push_back(x);
  }
  pdot_is_v_ = true;
  self_rate_.assign(n, 0.0);
  const double zero_d[3] = {0, 0, 0};
  const double v_zero[4] = {0, 0, 0, 0};
  for (const auto& xp : probes) {
    std::vector<double> u(std::max<size_t>(m, 1)), f0(n), fp(n), fm(n);
    veh_.controller(xp.data(), v_zero, u.data());
    veh_.dynamics(xp.data(), u.data(), zero_d, f0.data());
    for (size_t i = 0; i < 3; ++i)
      if (f0[i] != xp[i + 3]) pdot_is_v_ = false;
    for (size_t i = 0; i < n; ++i) {
      const double eps = 1e-4 * std::max(1.0, std::fabs(xp[i]));
      std::vector<double> xa = xp, xb = xp;
      xa[i] += eps;
      xb[i] -= eps;
      veh_.dynamics(xa.data(), u.data(), zero_d, fp.data());
      veh_.dynamics(xb.data(), u.data(), zero_d, fm.data());
      const double d = std::fabs(fp[i] - fm[i]) / (2 * eps);
      if (std::isfinite(d)) self_rate_[i] = std::max(self_rate_[i], d);
    }
  }
}

std::vector<bool> Predictor::self_dependent(double horizon) const {
  std::vector<bool> out(self_rate_.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = self_rate_[i] * horizon > 0.05;
  return out;
}

void Predictor::integrate(const double* x0, const double* v_hold, double t_hold, double duration,
                          double h, NominalTrajectory& out, const double* force, size_t force_steps,
                          size_t force_stride) const {
  const size_t n = veh_.n(), m = veh_.m();
  const size_t steps = steps_for(duration, h);
  const size_t hold = v_hold ? steps_for(t_hold, h) : 0;
  out.n = n;
  out.m = m;
  out.h = h;
  out.steps = steps;
  out.x.resize((steps + 1) * n);
  out.u.resize(steps * m);
  out.v.resize(steps * 4);
  std::copy(x0, x0 + n, out.x.begin());
  static constexpr double kZero[3] = {0, 0, 0};
  double k1[CAVERN_MAX_STATE], k2[CAVERN_MAX_STATE], k3[CAVERN_MAX_STATE], k4[CAVERN_MAX_STATE],
      xs[CAVERN_MAX_STATE];
  for (size_t k = 0; k < steps; ++k) {
    const double* x = out.x.data() + k * n;
    double* xn = out.x.data() + (k + 1) * n;
    const double* d = force && k < force_steps ? force + k * force_stride : kZero;
    double* v = out.v.data() + k * 4;
    double* u = out.u.data() + k * m;
    if (k < hold) {
      std::copy(v_hold, v_hold + 4, v);
    } else {
      backup_velocity(x, v);
    }
    veh_.controller(x, v, u);
    veh_.dynamics(x, u, d, k1);
    for (size_t i = 0; i < n; ++i) xs[i] = x[i] + 0.5 * h * k1[i];
    veh_.dynamics(xs, u, d, k2);
    for (size_t i = 0; i < n; ++i) xs[i] = x[i] + 0.5 * h * k2[i];
    veh_.dynamics(xs, u, d, k3);
    for (size_t i = 0; i < n; ++i) xs[i] = x[i] + h * k3[i];
    veh_.dynamics(xs, u, d, k4);
    for (size_t i = 0; i < n; ++i) xn[i] = x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    veh_.normalize(xn);
  }
}

std::vector<double> Predictor::drift_directions(double tau, double h) const {
  const size_t n = veh_.n();
  std::vector<double> x0(n);
  const double origin[3] = {0, 0, 0};
  veh_.hover_state(origin, 0.0, x0.data());
  NominalTrajectory ref, pert;
  integrate(x0.data(), nullptr, 0.0, tau, h, ref);
  std::vector<double> out(n * 3, 0.0);
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> x1 = x0;
    const double eps = 1e-4 * std::max(1.0, std::fabs(x0[i]));
    x1[i] += eps;
    integrate(x1.data(), nullptr, 0.0, tau, h, pert);
    for (int a = 0; a < 3; ++a) {
      const double g = (pert.final_state()[a] - ref.final_state()[a]) / eps;
      out[i * 3 + a] = std::isfinite(g) ? g : 0.0;
    }
  }
  return out;
}

}  // namespace cavern::filters

namespace cavern::filters {

ForceObserver::ForceObserver(const Predictor& pred, double window_s, double dt,
                             double max_force_n)
    : dt_(dt), max_force_(max_force_n) {
  if (!pred.position_rate_is_velocity())
    throw ParamError("/force_observer_s: the vehicle's position rate is not its velocity x[3..5]");
  window_ = std::max<size_t>(1, static_cast<size_t>(std::lround(window_s / dt)));
  v_.assign(window_ * 3, 0.0);
  t_.assign(window_, 0.0);
  fv_.assign(window_ * 3, 0.0);
  // G = d f_v / d d at hover, by finite differences of 1 N (f is affine in d for a force on
  // the centre of mass, so the difference is exact up to rounding).
  const VehicleRef& veh = pred.vehicle();
  const size_t n = veh.n();
  std::vector<double> x(n), u(veh.m()), f0(n), f1(n);
  const double origin[3] = {0, 0, 0}, zero[4] = {0, 0, 0, 0}, d0[3] = {0, 0, 0};
  veh.hover_state(origin, 0.0, x.data());
  veh.controller(x.data(), zero, u.data());
  veh.dynamics(x.data(), u.data(), d0, f0.data());
  double g[9];
  for (int b = 0; b < 3; ++b) {
    double d[3] = {0, 0, 0};
    d[b] = 1.0;
    veh.dynamics(x.data(), u.data(), d, f1.data());
    for (int a = 0; a < 3; ++a) g[a * 3 + b] = f1[3 + a] - f0[3 + a];
  }
  const double det = g[0] * (g[4] * g[8] - g[5] * g[7]) - g[1] * (g[3] * g[8] - g[5] * g[6]) +
                     g[2] * (g[3] * g[7] - g[4] * g[6]);
  if (!(std::fabs(det) > 1e-12))
    throw ParamError("/force_observer_s: the vehicle's velocity does not respond to a force");
  // adjugate / det
  ginv_[0] = (g[4] * g[8] - g[5] * g[7]) / det;
  ginv_[1] = (g[2] * g[7] - g[1] * g[8]) / det;
  ginv_[2] = (g[1] * g[5] - g[2] * g[4]) / det;
  ginv_[3] = (g[5] * g[6] - g[3] * g[8]) / det;
  ginv_[4] = (g[0] * g[8] - g[2] * g[6]) / det;
  ginv_[5] = (g[2] * g[3] - g[0] * g[5]) / det;
  ginv_[6] = (g[3] * g[7] - g[4] * g[6]) / det;
  ginv_[7] = (g[1] * g[6] - g[0] * g[7]) / det;
  ginv_[8] = (g[0] * g[4] - g[1] * g[3]) / det;
}

const double* ForceObserver::estimate(double t, const double* x_hat) {
  const double* v = x_hat + 3;
  const size_t slot = count_ % window_;  // holds tick k - N, the oldest
  if (count_ >= window_) {
    const double span = t - t_[slot], nd = static_cast<double>(window_);
    double gap[3] = {0, 0, 0};
    if (std::fabs(span - nd * dt_) < 0.5 * dt_) {  // no tick skipped: every term is dt long
      for (int a = 0; a < 3; ++a) {
        double s = 0;
        for (size_t j = 0; j < window_; ++j) s += fv_[j * 3 + a];
        gap[a] = (v[a] - v_[slot * 3 + a]) / (nd * dt_) - s / nd;
      }
    } else if (span > 0) {
      for (int a = 0; a < 3; ++a) {
        double s = 0;
        for (size_t i = 0; i < window_; ++i) {  // oldest first: tick k - N + i
          const size_t j = (slot + i) % window_;
          const double t_next = i + 1 < window_ ? t_[(j + 1) % window_] : t;
          s += fv_[j * 3 + a] * (t_next - t_[j]);
        }
        gap[a] = (v[a] - v_[slot * 3 + a] - s) / span;
      }
    }
    for (int a = 0; a < 3; ++a) {
      const double d = ginv_[a * 3] * gap[0] + ginv_[a * 3 + 1] * gap[1] + ginv_[a * 3 + 2] * gap[2];
      d_[a] = max_force_ > 0 && std::isfinite(d) ? std::clamp(d, -max_force_, max_force_) : 0.0;
    }
  }
  return d_;
}

void ForceObserver::record(const Predictor& pred, double t, const double* x_hat,
                           const double* v_cmd) {
  const size_t slot = count_ % window_;
  t_[slot] = t;
  const double* v = x_hat + 3;
  const VehicleRef& veh = pred.vehicle();
  double u[CAVERN_MAX_INPUT], f[CAVERN_MAX_STATE];
  const double d0[3] = {0, 0, 0};
  veh.controller(x_hat, v_cmd, u);
  veh.dynamics(x_hat, u, d0, f);
  for (int a = 0; a < 3; ++a) {
    v_[slot * 3 + a] = v[a];
    fv_[slot * 3 + a] = f[3 + a];
  }
  ++count_;
}

}  // namespace cavern::filters
