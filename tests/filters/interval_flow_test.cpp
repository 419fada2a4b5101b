// The interval flow by sampling: initial states in the box (corners included) and
// disturbance histories within the bound, integrated with the true model (RK4 at a step ten
// times finer than the flow's, the nominal input held over each flow step exactly as the
// enclosure assumes) must stay inside the position boxes at every sample time and inside the
// segment boxes at every fine time, for wide and for tight boxes.
#include "filters/backup/interval_flow.hpp"

#include <gtest/gtest.h>

#include <random>

#include "filter_test_util.hpp"
#include "filters/backup/prediction.hpp"

namespace cavern::test {
namespace {

using filters::IntervalFlow;
using filters::IntervalFlowConfig;
using filters::NominalTrajectory;
using filters::Predictor;
using filters::StateRole;

struct Case {
  double pos, vel, att, rate, other_rel, force;
  int substeps = 4;
};

// Returns the number of escapes; prints the final position half-widths.
template <class Owner>
int run_sampling(Owner& veh, StopHoverOwned& bk, const std::vector<double>& x_hat, double T,
                 double h, const Case& c, int samples, unsigned seed, double* final_halfwidth) {
  Predictor pred(VehicleRef(vehicle_ref(veh)), BackupRef(backup_ref(bk)));
  const size_t n = pred.n();
  NominalTrajectory nom;
  pred.integrate(x_hat.data(), nullptr, 0.0, T, h, nom);
  IntervalFlowConfig cfg;
  cfg.max_force_n = c.force;
  cfg.substeps = c.substeps;
  cfg.faces = pred.self_dependent(T);
  cfg.halfwidth.resize(n);
  for (size_t i = 0; i < n; ++i) {
    switch (pred.roles()[i]) {
      case StateRole::kPosition:
        cfg.halfwidth[i] = c.pos;
        break;
      case StateRole::kVelocity:
        cfg.halfwidth[i] = c.vel;
        break;
      case StateRole::kAttitude:
        cfg.halfwidth[i] = c.att;
        break;
      case StateRole::kRate:
        cfg.halfwidth[i] = c.rate;
        break;
      case StateRole::kOther:
        cfg.halfwidth[i] = c.other_rel * std::fabs(x_hat[i]);
        break;
    }
  }
  IntervalFlow flow;
  filters::integrate_interval(pred, nom, x_hat.data(), cfg, flow);
  EXPECT_TRUE(flow.ok);
  if (!flow.ok) return -1;
  for (int a = 0; a < 3; ++a)
    final_halfwidth[a] =
        0.5 * (flow.point_box[nom.steps * 6 + 3 + a] - flow.point_box[nom.steps * 6 + a]);

  const VehicleRef& v = pred.vehicle();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::bernoulli_distribution coin(0.5);
  const int sub = 10;
  const double dt = h / sub;
  const double tol = 1e-9;  // the reference integrator's own error is far below this
  int escapes = 0;
  std::vector<double> x(n), k1(n), k2(n), k3(n), k4(n), xs(n);
  for (int s = 0; s < samples; ++s) {
    const bool corner = s < samples / 4;
    const int dist_kind = s % 3;  // 0: bang-bang per fine step, 1: uniform, 2: constant corner
    double dconst[3];
    for (double& d : dconst) d = coin(rng) ? c.force : -c.force;
    for (size_t i = 0; i < n; ++i) {
      const double w = cfg.halfwidth[i];
      x[i] = x_hat[i] + (corner ? (coin(rng) ? w : -w) : w * uni(rng));
    }
    for (size_t k = 0; k < nom.steps; ++k) {
      const double* u = nom.input(k);
      const double* sl = &flow.seg_box[k * 6];
      for (int j = 0; j < sub; ++j) {
        double d[3];
        for (int a = 0; a < 3; ++a)
          d[a] = dist_kind == 0   ? (coin(rng) ? c.force : -c.force)
                 : dist_kind == 1 ? c.force * uni(rng)
                                  : dconst[a];
        v.dynamics(x.data(), u, d, k1.data());
        for (size_t i = 0; i < n; ++i) xs[i] = x[i] + 0.5 * dt * k1[i];
        v.dynamics(xs.data(), u, d, k2.data());
        for (size_t i = 0; i < n; ++i) xs[i] = x[i] + 0.5 * dt * k2[i];
        v.dynamics(xs.data(), u, d, k3.data());
        for (size_t i = 0; i < n; ++i) xs[i] = x[i] + dt * k3[i];
        v.dynamics(xs.data(), u, d, k4.data());
        for (size_t i = 0; i < n; ++i) x[i] += dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        for (int a = 0; a < 3; ++a)
          if (x[a] < sl[a] - tol || x[a] > sl[3 + a] + tol) ++escapes;
      }
      const double* pb = &flow.point_box[(k + 1) * 6];
      for (int a = 0; a < 3; ++a)
        if (x[a] < pb[a] - tol || x[a] > pb[3 + a] + tol) {
          if (escapes < 5)
            ADD_FAILURE() << "sample " << s << " axis " << a << " step " << k + 1 << ": " << x[a]
                          << " not in [" << pb[a] << ", " << pb[3 + a] << "]";
          ++escapes;
        }
    }
  }
  return escapes;
}

// A moving quadrotor state: hover, then 1 s of a (3, 1, 0.5) m/s command.
std::vector<double> moving_quad(QuadOwned& q) {
  Plant plant(vehicle_ref(q), 0.001, 0.01);
  const double p0[3] = {0, 0, 1.5};
  q.model().hover_state(p0, 0.3, plant.x().data());
  const double v[4] = {3, 1, 0.5, 0.2};
  for (int i = 0; i < 100; ++i) plant.step(v);
  return plant.x();
}

TEST(IntervalFlow, Quadrotor16WideBoxesEncloseSampledTrajectories) {
  QuadOwned q;
  StopHoverOwned bk;
  const auto x = moving_quad(q);
  const double deg = M_PI / 180;
  double hw[3];
  const int esc =
      run_sampling(q, bk, x, 1.0, 0.01, {0.05, 0.05, 0.5 * deg, 1.0 * deg, 0.0, 1.0}, 1000, 1, hw);
  EXPECT_EQ(esc, 0);
  std::printf("quadrotor16 wide, T=1 s: final position half-widths %.3f %.3f %.3f m\n", hw[0],
              hw[1], hw[2]);
}

TEST(IntervalFlow, Quadrotor16TightBoxesEncloseSampledTrajectories) {
  QuadOwned q;
  StopHoverOwned bk;
  const auto x = moving_quad(q);
  double hw[3];
  // Tight: the truncation error of the step is what matters here.
  const int esc =
      run_sampling(q, bk, x, 1.0, 0.01, {1e-7, 1e-7, 1e-8, 1e-8, 1e-9, 1e-6}, 1000, 2, hw);
  EXPECT_EQ(esc, 0);
  std::printf("quadrotor16 tight, T=1 s: final position half-widths %.2e %.2e %.2e m\n", hw[0],
              hw[1], hw[2]);
}

// Braking from 5 m/s with the filter's defaults (3 enclosure steps per 10 ms, rotor speeds
// +-0.1 % wide): the rotor speeds go through the vehicle's scalar_component_step.
TEST(IntervalFlow, Quadrotor16BrakingWithRotorWidthEncloses) {
  QuadOwned q;
  StopHoverOwned bk;
  Plant plant(vehicle_ref(q), 0.001, 0.01);
  const double p0[3] = {0, 0, 1.5};
  q.model().hover_state(p0, 0.0, plant.x().data());
  const double v[4] = {5, 0, 0, 0};
  for (int i = 0; i < 250; ++i) plant.step(v);
  const double deg = M_PI / 180;
  double hw[3];
  const int esc = run_sampling(q, bk, plant.x(), 1.5, 0.01,
                               {0.05, 0.05, 0.5 * deg, 1.0 * deg, 1e-3, 1.0, 3}, 500, 6, hw);
  EXPECT_EQ(esc, 0);
  std::printf("quadrotor16 braking, T=1.5 s: final position half-widths %.3f %.3f %.3f m\n", hw[0],
              hw[1], hw[2]);
}

TEST(IntervalFlow, Quadrotor16ZeroWidthStillEncloses) {
  QuadOwned q;
  StopHoverOwned bk;
  const auto x = moving_quad(q);
  double hw[3];
  const int esc = run_sampling(q, bk, x, 0.5, 0.02, {0, 0, 0, 0, 0, 0}, 50, 3, hw);
  EXPECT_EQ(esc, 0);
  EXPECT_GT(hw[0], 0.0);  // the truncation enclosure alone has a width
}

TEST(IntervalFlow, PointMassFaceBoundsEnclose) {
  PointMassOwned pm;
  StopHoverOwned bk;
  std::vector<double> x = {0, 0, 1, 4, -1, 0.5};
  double hw[3];
  const int esc = run_sampling(pm, bk, x, 1.5, 0.01, {0.05, 0.05, 0, 0, 0, 1.0, 1}, 1000, 4, hw);
  EXPECT_EQ(esc, 0);
  // The velocity decays (tau = 0.3 s): with face bounds the box must stay bounded, with the
  // generic bound it would grow like (1 + h / tau)^N.
  EXPECT_LT(hw[0], 2.0);
  std::printf("point_mass wide, T=1.5 s: final position half-widths %.3f %.3f %.3f m\n", hw[0],
              hw[1], hw[2]);
}

TEST(IntervalFlow, PointMassTightBoxes) {
  PointMassOwned pm;
  StopHoverOwned bk;
  std::vector<double> x = {0, 0, 1, 4, -1, 0.5};
  double hw[3];
  const int esc = run_sampling(pm, bk, x, 1.5, 0.01, {1e-8, 1e-8, 0, 0, 0, 1e-7}, 1000, 5, hw);
  EXPECT_EQ(esc, 0);
}

}  // namespace
}  // namespace cavern::test
