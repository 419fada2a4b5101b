// Filter plugin `cbf_qp`: the classic velocity-level control-barrier-function QP (baseline).
//
// Over the k nearest sensed points o_i of the estimated position p:
//   h_i = |p - o_i| - (r + hard_margin_m),   n_i = (p - o_i) / |p - o_i| = grad_p h_i,
//   minimise |v - v_in|^2 over v in R^3  subject to  n_i . v >= -alpha h_i  (i = 1..m),
// treating the velocity command as the control of a single integrator p' = v (the vehicle's
// velocity controller is assumed to track it). The yaw rate passes through unchanged.
//
// Exact solver (solve_cbf_qp). The problem is a strictly convex QP in 3 variables, so its
// unique minimiser is the unique KKT point. At the optimum the active constraints' normals
// can be reduced (Caratheodory) to a linearly independent subset of at most 3 whose
// multipliers are >= 0. The solver enumerates the subsets W of size 0, 1, 2, 3 in that
// order (at most 1 + m + m(m-1)/2 + m(m-1)(m-2)/6 of them, 93 for m = 8), skips those with
// linearly dependent normals (Gram determinant below 1e-12), solves the equality-constrained
// projection v = v_in + A_W^T mu, (A_W A_W^T) mu = b_W - A_W v_in, and returns the first v
// with mu >= -1e-12 and every constraint satisfied within 1e-9: that point satisfies the KKT
// conditions, hence is the minimiser. A feasible problem always has such a subset.
// Infeasible case (no subset qualifies; possible only when some h_i < 0, because v = 0 is
// feasible whenever every h_i >= 0): the filter returns the backup policy's v_b(x_hat) and
// reports backup_active = 1 (the "stop" fallback; the QP gives no least-violation answer).
//
// Params (key, unit, default):
//  k              -     8     number of nearest points used as constraints (1..32)
//  alpha          1/s   2.0   class-K gain of the barrier condition
//  hard_margin_m  m     0.2   hard margin in h_i
// Diagnostics: h_T = min_i h_i; lambda = 1 - |v_safe - v_in| / |v_in| (clipped to [0, 1]);
// backup_active = 1 only in the infeasible fallback.
#ifndef CAVERN_FILTERS_CBF_QP_HPP
#define CAVERN_FILTERS_CBF_QP_HPP

#include <cavern/sdk.hpp>
#include <vector>

namespace cavern::filters {

struct QpResult {
  bool feasible = false;
  double v[3] = {0, 0, 0};
  int active = 0;  // size of the active set found
};

// min |v - v_in|^2 s.t. a_i . v >= b_i, rows a = 3*m numbers, b = m numbers.
QpResult solve_cbf_qp(const double* v_in, const double* a, const double* b, size_t m);

class CbfQp {
 public:
  struct Params {
    int k = 8;
    double alpha = 2.0;
    double hard_margin_m = 0.2;
  };
  static const ParamTable<Params>& param_table();

  CbfQp(const Params& p, const cavern_host* host);
  // For tests: no backup (the infeasible fallback is then v = 0, yaw rate passed).
  CbfQp(const Params& p, double collision_radius);

  void filter(const cavern_filter_input& in, cavern_filter_output& out);

 private:
  Params p_;
  double r_;
  cavern::BackupRef backup_;
  cavern::VehicleRef vehicle_;
  bool have_backup_ = false;
  std::vector<size_t> idx_;
  std::vector<double> a_, b_;
};

}  // namespace cavern::filters

#endif
