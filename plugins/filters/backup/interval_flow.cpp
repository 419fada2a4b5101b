// Compiled with -frounding-math (INTERVAL_SOURCES). Everything between the RoundingGuard's
// construction and destruction runs with the FPU rounding upward; only interval operations
// and copies happen there, the nominal trajectory is computed before by the caller.
#include "interval_flow.hpp"

#include <algorithm>
#include <cmath>

namespace cavern::filters {

namespace {

using I = IntervalRaw;

bool finite(const I& v) { return std::isfinite(v.lower()) && std::isfinite(v.upper()); }

// Intersection that keeps `a` if the two are (numerically) disjoint; they cannot be
// disjoint in exact arithmetic since both enclose the same solutions.
I meet(const I& a, const I& b) {
  const double lo = std::max(a.lower(), b.lower());
  const double hi = std::min(a.upper(), b.upper());
  return lo <= hi ? I(lo, hi) : a;
}

struct Evaluator {
  const VehicleRef& veh;
  size_t n;
  cavern_interval d[3];
  int evals = 0;
  // f over a box; false if a bound is not finite.
  bool operator()(const I* x, const double* u, I* out) {
    cavern_interval xa[CAVERN_MAX_STATE], fa[CAVERN_MAX_STATE];
    for (size_t i = 0; i < n; ++i) xa[i] = to_abi(x[i]);
    veh.dynamics_interval(xa, u, d, fa);
    ++evals;
    for (size_t i = 0; i < n; ++i) {
      out[i] = from_abi(fa[i]);
      if (!finite(out[i]) || !(fa[i].lo <= fa[i].hi)) return false;
    }
    return true;
  }
  // Component i of f over a box given in ABI form (the vehicle's component hook if it has
  // one, else the whole f); false if it is not finite.
  bool component(const cavern_interval* xa, const double* u, size_t i, I& out) {
    cavern_interval fa;
    veh.dynamics_interval_component(i, xa, u, d, &fa);
    if (veh.has_dynamics_interval_component())
      ++component_evals;
    else
      ++evals;
    out = from_abi(fa);
    return finite(out) && fa.lo <= fa.hi;
  }
  int component_evals = 0;
  // The vehicle's scalar_component_step on component i, remembered per component (a
  // component either is scalar or is not); false if it is not or the result is not finite.
  bool scalar(size_t i, const I& x0, const I& range, const double* u, double h, I& out) {
    if (is_scalar[i] == 0) return false;
    cavern_interval r{};
    const bool handled = veh.scalar_component_step(i, to_abi(x0), to_abi(range), u, h, &r);
    is_scalar[i] = handled ? 1 : 0;
    if (!handled) return false;
    ++scalar_steps;
    out = from_abi(r);
    return finite(out) && r.lo <= r.hi;
  }
  signed char is_scalar[CAVERN_MAX_STATE];  // -1 unknown, 0 no, 1 yes
  int scalar_steps = 0;
};

}  // namespace

void integrate_interval(const Predictor& pred, const NominalTrajectory& nominal,
                        const double* x_hat, const IntervalFlowConfig& cfg, IntervalFlow& out) {
  const size_t n = pred.n();
  const size_t steps = nominal.steps;
  out.ok = false;
  out.steps = 0;
  out.point_box.assign((steps + 1) * 6, 0.0);
  out.seg_box.assign(steps * 6, 0.0);
  out.final_box.assign(n, cavern_interval{0, 0});
  out.h_b_lower = -INFINITY;
  out.h_b_provided = false;
  const bool second = cfg.second_order_position && pred.position_rate_is_velocity();
  std::vector<bool> faces = cfg.faces;
  faces.resize(n, false);

  RoundingGuard guard;  // one per flow
  Evaluator f{pred.vehicle(), n, {}, 0};
  std::fill_n(f.is_scalar, n, pred.vehicle().has_scalar_component_step() ? -1 : 0);
  const I dbox(-cfg.max_force_n, cfg.max_force_n);
  for (auto& di : f.d) di = to_abi(dbox);
  const int subs = std::max(1, cfg.substeps);
  const double hr = nominal.h / subs;  // the enclosure's own step; u is held over all of them
  const I h(hr);
  const I h01(0.0, hr);
  const I half_h2 = h * h / 2.0;
  const I h2_01 = I(0.0, half_h2.upper());

  I X[CAVERN_MAX_STATE], B[CAVERN_MAX_STATE], E[CAVERN_MAX_STATE], F[CAVERN_MAX_STATE],
      G[CAVERN_MAX_STATE], Xn[CAVERN_MAX_STATE];
  cavern_interval Ea[CAVERN_MAX_STATE];  // E in ABI form for the face bounds
  for (size_t i = 0; i < n; ++i) {
    const double w = i < cfg.halfwidth.size() ? cfg.halfwidth[i] : 0.0;
    X[i] = I(x_hat[i]) + I(-w, w);
  }
  auto store_point = [&](size_t k) {
    for (int a = 0; a < 3; ++a) {
      out.point_box[k * 6 + a] = X[a].lower();
      out.point_box[k * 6 + 3 + a] = X[a].upper();
    }
  };
  store_point(0);
  bool have_guess = false;
  auto report_evals = [&] {
    out.dynamics_evals = f.evals;
    out.component_evals = f.component_evals;
    out.scalar_steps = f.scalar_steps;
  };

  for (size_t k = 0; k < steps; ++k) {
    const double* u = nominal.input(k);
    double seg_hull[6] = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY};
    for (int sub = 0; sub < subs; ++sub) {
      if (!have_guess) {
        if (!f(X, u, G)) {
          report_evals();
          return;
        }
        have_guess = true;
      }
      // 1. A priori enclosure.
      for (size_t i = 0; i < n; ++i) {
        const I inc = h01 * G[i];
        const double w = inc.upper() - inc.lower();
        const double pad =
            0.1 * w + 1e-12 * (1.0 + std::fabs(X[i].lower()) + std::fabs(X[i].upper()));
        B[i] = I(X[i].lower() + inc.lower() - pad, X[i].upper() + inc.upper() + pad);
      }
      bool verified = false;
      for (int it = 0; it < cfg.max_apriori_iters && !verified; ++it) {
        if (!f(B, u, F)) break;
        verified = true;
        for (size_t i = 0; i < n; ++i) {
          E[i] = X[i] + h01 * F[i];
          if (!(E[i].lower() > B[i].lower() && E[i].upper() < B[i].upper())) verified = false;
        }
        if (!verified) {
          for (size_t i = 0; i < n; ++i) {
            // Picard-style iteration B <- X + [0,h] f(B), inflated (a contraction when
            // h Lip(f) < 1; inflating the hull instead can chase itself forever).
            const double lo = E[i].lower(), hi = E[i].upper();
            const double pad = 0.1 * (hi - lo) + 1e-12 * (1.0 + std::fabs(lo) + std::fabs(hi));
            B[i] = I(lo - pad, hi + pad);
          }
        }
      }
      if (!verified || !f(E, u, F)) {
        report_evals();
        return;
      }
      // E is an enclosure of the step; tighten with F = f(E).
      for (size_t i = 0; i < n; ++i) E[i] = meet(E[i], X[i] + h01 * F[i]);

      // 2. Generic components.
      for (size_t i = 0; i < n; ++i) Xn[i] = meet(X[i] + h * F[i], E[i]);
      // 3. Position, second order; segment box.
      double seg[6];
      for (int a = 0; a < 3; ++a) {
        I seg_a = E[a];
        if (second) {
          Xn[a] = meet(Xn[a], X[a] + h * X[a + 3] + half_h2 * F[a + 3]);
          seg_a = meet(seg_a, X[a] + h01 * X[a + 3] + h2_01 * F[a + 3]);
        }
        seg[a] = seg_a.lower();
        seg[3 + a] = seg_a.upper();
      }
      // 5. Scalar components (the vehicle's own step, see the header), before the face bounds,
      // which they make unnecessary.
      bool scalar_done[CAVERN_MAX_STATE];
      for (size_t i = 0; i < n; ++i) {
        I si;
        scalar_done[i] = f.scalar(i, X[i], E[i], u, hr, si);
        if (scalar_done[i]) Xn[i] = meet(Xn[i], si);
      }
      // 4. Face bounds for self-dependent components (only f_i of each face box is needed).
      // The face box S is E with component i replaced; E is converted to the ABI once per
      // step and only component i is swapped in and back.
      bool have_ea = false;
      for (size_t i = 0; i < n; ++i) {
        if (!faces[i] || scalar_done[i]) continue;
        if (!have_ea) {
          for (size_t j = 0; j < n; ++j) Ea[j] = to_abi(E[j]);
          have_ea = true;
        }
        I fs;
        Ea[i] = to_abi(meet(I(X[i].lower()) + h01 * F[i], E[i]));
        const bool lo_ok = f.component(Ea, u, i, fs);
        const double lo = lo_ok ? (I(X[i].lower()) + h * fs).lower() : 0.0;
        bool hi_ok = false;
        double hi = 0.0;
        if (lo_ok) {
          Ea[i] = to_abi(meet(I(X[i].upper()) + h01 * F[i], E[i]));
          hi_ok = f.component(Ea, u, i, fs);
          if (hi_ok) hi = (I(X[i].upper()) + h * fs).upper();
        }
        Ea[i] = to_abi(E[i]);
        if (lo_ok && hi_ok && lo <= hi) Xn[i] = meet(Xn[i], I(lo, hi));
      }
      for (size_t i = 0; i < n; ++i) {
        X[i] = Xn[i];
        G[i] = F[i];
      }
      for (int a = 0; a < 3; ++a) {
        seg_hull[a] = std::min(seg_hull[a], seg[a]);
        seg_hull[3 + a] = std::max(seg_hull[3 + a], seg[3 + a]);
      }
    }  // substeps
    for (int a = 0; a < 6; ++a) out.seg_box[k * 6 + a] = seg_hull[a];
    store_point(k + 1);
    out.steps = k + 1;
  }

  cavern_interval xa[CAVERN_MAX_STATE];
  for (size_t i = 0; i < n; ++i) xa[i] = to_abi(X[i]);
  for (size_t i = 0; i < n; ++i) out.final_box[i] = xa[i];
  const cavern_kinematics_interval kin = pred.vehicle().kinematics_interval(xa);
  const double hb = pred.backup().backup_set_lower(kin);
  out.h_b_provided = !(hb == -INFINITY);
  out.h_b_lower = hb;
  report_evals();
  out.ok = true;
}

}  // namespace cavern::filters
