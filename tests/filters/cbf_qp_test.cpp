// cbf_qp's exact active-set solve against independent solvers on random small problems.
#include "filters/cbf_qp/cbf_qp.hpp"

#include <gtest/gtest.h>

#include <random>

#include "filter_test_util.hpp"

namespace cavern::test {
namespace {

using filters::solve_cbf_qp;

double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Hildreth's dual coordinate ascent, run to convergence: an independent brute-force solver.
void hildreth(const double* v0, const std::vector<double>& a, const std::vector<double>& b,
              double* v) {
  const size_t m = b.size();
  std::vector<double> mu(m, 0.0);
  for (int c = 0; c < 3; ++c) v[c] = v0[c];
  for (int sweep = 0; sweep < 200000; ++sweep) {
    double change = 0;
    for (size_t i = 0; i < m; ++i) {
      const double* ai = &a[3 * i];
      const double step = (b[i] - dot3(ai, v)) / dot3(ai, ai);
      const double nm = std::max(0.0, mu[i] + step);
      const double d = nm - mu[i];
      mu[i] = nm;
      for (int c = 0; c < 3; ++c) v[c] += d * ai[c];
      change = std::max(change, std::fabs(d));
    }
    if (change < 1e-15) break;
  }
}

TEST(CbfQp, EqualsBruteForceOnRandomProblems) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> msz(1, 8);
  std::uniform_real_distribution<double> slack(0.0, 1.0);
  int checked = 0, active3 = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const size_t m = static_cast<size_t>(msz(rng));
    std::vector<double> a(3 * m), b(m);
    double vf[3] = {g(rng), g(rng), g(rng)};  // a feasible point by construction
    for (size_t i = 0; i < m; ++i) {
      double n[3] = {g(rng), g(rng), g(rng)};
      const double l = std::sqrt(dot3(n, n));
      for (int c = 0; c < 3; ++c) a[3 * i + c] = n[c] / l;
      // Some constraints pass through the feasible point (degenerate vertices).
      b[i] = dot3(&a[3 * i], vf) - (trial % 5 == 0 ? 0.0 : slack(rng));
    }
    double v0[3] = {3 * g(rng), 3 * g(rng), 3 * g(rng)};
    const auto r = solve_cbf_qp(v0, a.data(), b.data(), m);
    ASSERT_TRUE(r.feasible) << "trial " << trial;
    double vh[3];
    hildreth(v0, a, b, vh);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.v[c], vh[c], 1e-6) << "trial " << trial;
    // No feasible random point near the solution is better.
    std::uniform_real_distribution<double> box(-0.5, 0.5);
    auto cost = [&](const double* v) {
      double s = 0;
      for (int c = 0; c < 3; ++c) s += (v[c] - v0[c]) * (v[c] - v0[c]);
      return s;
    };
    const double best = cost(r.v);
    for (int s = 0; s < 300; ++s) {
      double v[3] = {r.v[0] + box(rng), r.v[1] + box(rng), r.v[2] + box(rng)};
      bool ok = true;
      for (size_t i = 0; i < m; ++i) ok = ok && dot3(&a[3 * i], v) >= b[i];
      if (ok) {
        EXPECT_GE(cost(v), best - 1e-9);
      }
    }
    if (r.active == 3) ++active3;
    ++checked;
  }
  EXPECT_EQ(checked, 2000);
  EXPECT_GT(active3, 10);  // the 3-active case is exercised
}

TEST(CbfQp, InfeasibleIsReported) {
  // x >= 1 and -x >= 1.
  const double a[6] = {1, 0, 0, -1, 0, 0};
  const double b[2] = {1, 1};
  const double v0[3] = {0, 0, 0};
  EXPECT_FALSE(solve_cbf_qp(v0, a, b, 2).feasible);
}

TEST(CbfQp, FilterSlowsTheApproachToAWall) {
  filters::CbfQp f(filters::CbfQp::Params{}, 0.25);
  Cloud wall = Cloud::wall_x(1.45, 0, 0, 2.0, 0.1);
  double x[6] = {0, 0, 0, 0, 0, 0};
  const double v_in[4] = {5, 0, 0, 0.3};
  cavern_filter_input in{0.0, x, 6, v_in, wall.abi()};
  cavern_filter_output out = fresh_output();
  f.filter(in, out);
  // h = 1.45 - 0.45 = 1 on the nearest point: n . v >= -2 -> v_x <= 2.
  EXPECT_NEAR(out.h_T, 1.0, 1e-12);
  EXPECT_NEAR(out.v_safe[0], 2.0, 1e-9);
  EXPECT_NEAR(out.v_safe[1], 0.0, 1e-9);
  EXPECT_EQ(out.v_safe[3], 0.3);
  EXPECT_GT(out.lambda, 0.0);
  EXPECT_LT(out.lambda, 1.0);
}

}  // namespace
}  // namespace cavern::test
