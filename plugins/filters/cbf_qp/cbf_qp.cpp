#include "cbf_qp.hpp"

#include <algorithm>
#include <cmath>

#include "../geofence/geofence.hpp"

namespace cavern::filters {

namespace {

constexpr double kDetEps = 1e-12;
constexpr double kMuEps = 1e-12;
constexpr double kFeasEps = 1e-9;

double dot3(const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; }

// Solves the s x s (s <= 3) symmetric system G mu = r by Cramer's rule; false if singular.
bool solve_small(int s, const double G[3][3], const double* r, double* mu) {
  if (s == 1) {
    if (!(G[0][0] > kDetEps)) return false;
    mu[0] = r[0] / G[0][0];
    return true;
  }
  if (s == 2) {
    const double det = G[0][0] * G[1][1] - G[0][1] * G[1][0];
    if (!(det > kDetEps)) return false;
    mu[0] = (r[0] * G[1][1] - G[0][1] * r[1]) / det;
    mu[1] = (G[0][0] * r[1] - r[0] * G[1][0]) / det;
    return true;
  }
  const double c00 = G[1][1] * G[2][2] - G[1][2] * G[2][1];
  const double c01 = G[1][2] * G[2][0] - G[1][0] * G[2][2];
  const double c02 = G[1][0] * G[2][1] - G[1][1] * G[2][0];
  const double det = G[0][0] * c00 + G[0][1] * c01 + G[0][2] * c02;
  if (!(det > kDetEps)) return false;
  const double inv[3][3] = {
      {c00, G[0][2] * G[2][1] - G[0][1] * G[2][2], G[0][1] * G[1][2] - G[0][2] * G[1][1]},
      {c01, G[0][0] * G[2][2] - G[0][2] * G[2][0], G[0][2] * G[1][0] - G[0][0] * G[1][2]},
      {c02, G[0][1] * G[2][0] - G[0][0] * G[2][1], G[0][0] * G[1][1] - G[0][1] * G[1][0]}};
  for (int i = 0; i < 3; ++i)
    mu[i] = (inv[i][0] * r[0] + inv[i][1] * r[1] + inv[i][2] * r[2]) / det;
  return true;
}

}  // namespace

QpResult solve_cbf_qp(const double* v_in, const double* a, const double* b, size_t m) {
  QpResult res;
  auto feasible = [&](const double* v) {
    for (size_t i = 0; i < m; ++i)
      if (dot3(a + 3 * i, v) < b[i] - kFeasEps) return false;
    return true;
  };
  // Active set of size 0.
  if (feasible(v_in)) {
    res.feasible = true;
    for (int i = 0; i < 3; ++i) res.v[i] = v_in[i];
    return res;
  }
  size_t w[3];
  // Tries the working set w[0..s-1]; true (and res filled) if it is the KKT point.
  auto try_set = [&](int s) {
    double G[3][3], r[3], mu[3];
    for (int i = 0; i < s; ++i) {
      const double* ai = a + 3 * w[i];
      for (int j = 0; j < s; ++j) G[i][j] = dot3(ai, a + 3 * w[j]);
      r[i] = b[w[i]] - dot3(ai, v_in);
    }
    if (!solve_small(s, G, r, mu)) return false;
    for (int i = 0; i < s; ++i)
      if (mu[i] < -kMuEps) return false;
    double v[3] = {v_in[0], v_in[1], v_in[2]};
    for (int i = 0; i < s; ++i)
      for (int c = 0; c < 3; ++c) v[c] += mu[i] * a[3 * w[i] + c];
    if (!feasible(v)) return false;
    res.feasible = true;
    res.active = s;
    for (int c = 0; c < 3; ++c) res.v[c] = v[c];
    return true;
  };
  for (size_t i = 0; i < m; ++i) {
    w[0] = i;
    if (try_set(1)) return res;
  }
  for (size_t i = 0; i < m; ++i)
    for (size_t j = i + 1; j < m; ++j) {
      w[0] = i;
      w[1] = j;
      if (try_set(2)) return res;
    }
  for (size_t i = 0; i < m; ++i)
    for (size_t j = i + 1; j < m; ++j)
      for (size_t k = j + 1; k < m; ++k) {
        w[0] = i;
        w[1] = j;
        w[2] = k;
        if (try_set(3)) return res;
      }
  return res;  // infeasible
}

const ParamTable<CbfQp::Params>& CbfQp::param_table() {
  using P = Params;
  static const ParamTable<P> t{
      integer("k", &P::k, "", "number of nearest sensed points used as constraints",
              between(1, 32)),
      number("alpha", &P::alpha, "1/s", "class-K gain: n_i . v >= -alpha h_i", positive()),
      number("hard_margin_m", &P::hard_margin_m, "m", "hard margin in h_i", non_negative()),
  };
  return t;
}

CbfQp::CbfQp(const Params& p, const cavern_host* host) : p_(p), r_(0.25) {
  if (host) {
    vehicle_ = VehicleRef(host->vehicle);
    r_ = vehicle_.info().collision_radius_m;
    if (host->backup.vt && host->backup.self) {
      backup_ = BackupRef(host->backup);
      have_backup_ = true;
    }
  }
}

CbfQp::CbfQp(const Params& p, double collision_radius) : p_(p), r_(collision_radius) {}

void CbfQp::filter(const cavern_filter_input& in, cavern_filter_output& out) {
  for (int i = 0; i < 4; ++i) out.v_safe[i] = in.v_in[i];
  out.backup_active = 0;
  out.lambda = 1.0;
  const cavern_obstacles* obs = in.obstacles;
  if (!obs || obs->count == 0 || !obs->k_nearest) return;
  const double* p = in.x_hat;
  idx_.resize(static_cast<size_t>(p_.k));
  const size_t m = obs->k_nearest(obs->ctx, p, idx_.size(), idx_.data());
  a_.resize(3 * m);
  b_.resize(m);
  const double inflate = r_ + p_.hard_margin_m;
  double h_min = INFINITY;
  size_t used = 0;
  for (size_t i = 0; i < m; ++i) {
    const double* o = obs->points + 3 * idx_[i];
    double d[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]};
    const double dist = std::sqrt(dot3(d, d));
    const double h = dist - inflate;
    h_min = std::min(h_min, h);
    if (dist < 1e-12) continue;  // no gradient on the point itself
    for (int c = 0; c < 3; ++c) a_[3 * used + c] = d[c] / dist;
    b_[used] = -p_.alpha * h;
    ++used;
  }
  out.h_T = h_min;
  const QpResult r = solve_cbf_qp(in.v_in, a_.data(), b_.data(), used);
  if (r.feasible) {
    for (int c = 0; c < 3; ++c) out.v_safe[c] = r.v[c];
  } else if (have_backup_) {
    backup_.velocity(vehicle_.kinematics(in.x_hat), out.v_safe, obs);
    out.backup_active = 1;
  } else {
    for (int c = 0; c < 3; ++c) out.v_safe[c] = 0.0;
    out.backup_active = 1;
  }
  out.lambda = intervention_lambda(in.v_in, out.v_safe);
}

}  // namespace cavern::filters
