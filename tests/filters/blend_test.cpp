// The blend of Eq. 22-23 inside the backup filter.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <iostream>
#include <random>

#include "filter_test_util.hpp"
#include "filters/backup/backup_filter.hpp"

namespace cavern::test {
namespace {

using filters::BackupFilter;
using filters::blend_lambda;

TEST(Blend, LambdaLaw) {
  EXPECT_EQ(blend_lambda(0.0, 0.3), 0.0);
  EXPECT_EQ(blend_lambda(-1.0, 0.3), 0.0);
  EXPECT_EQ(blend_lambda(NAN, 0.3), 0.0);
  EXPECT_LT(blend_lambda(1e-6, 0.3), 1e-4);
  EXPECT_GT(blend_lambda(5.0, 0.3), 0.999999);
  double prev = 0;
  for (double h = 0.001; h < 3; h *= 1.5) {
    const double l = blend_lambda(h, 0.3);
    EXPECT_GT(l, prev);
    prev = l;
  }
  EXPECT_NEAR(blend_lambda(0.1, 0.3), 1 - std::exp(-1.0), 1e-15);
}

struct Fixture {
  PointMassOwned pm;
  StopHoverOwned bk;
  cavern_uncertainty unc{0.05, 0.05, 0.0, 0.0, 1.0};
  filters::Predictor pred() { return {VehicleRef(vehicle_ref(pm)), BackupRef(backup_ref(bk))}; }
};

// Hovering at the origin, 1 m/s command towards a wall at x = wall_x.
cavern_filter_output run_once(BackupFilter& f, double wall_x, std::vector<double> x = {}) {
  Cloud wall = Cloud::wall_x(wall_x, 0, 0, 2.0, 0.1);
  if (x.empty()) x = {0, 0, 0, 0, 0, 0};
  const double v_in[4] = {1, 0, 0, 0.1};
  cavern_filter_input in{0.0, x.data(), static_cast<uint32_t>(x.size()), v_in, wall.abi()};
  cavern_filter_output out = fresh_output();
  f.filter(in, out);
  return out;
}

TEST(Blend, FarFromObstaclesPassesTheCommand) {
  Fixture fx;
  for (bool robust : {false, true}) {
    filters::BackupParams p;
    p.robust = robust;
    BackupFilter f(p, fx.pred(), fx.unc, 0.01);
    const auto out = run_once(f, 100.0);
    EXPECT_GT(out.lambda, 0.999999);
    EXPECT_NEAR(out.v_safe[0], 1.0, 1e-5);
    EXPECT_NEAR(out.v_safe[3], 0.1, 1e-6);
    EXPECT_EQ(out.backup_active, 0);
  }
}

TEST(Blend, LambdaGoesToZeroAsTheBarrierGoesToZero) {
  Fixture fx;
  for (bool robust : {false, true}) {
    filters::BackupParams p;
    p.robust = robust;
    BackupFilter f(p, fx.pred(), fx.unc, 0.01);
    // A vehicle at rest: the backup trajectory stays put, h_T = wall distance - 0.45
    // (nominal) or less (robust boxes). Move the wall in and watch lambda fall to 0.
    double prev_lambda = 1.0, prev_h = INFINITY;
    bool crossed = false;
    for (double wx = 3.0; wx > 0.2; wx -= 0.01) {
      const auto out = run_once(f, wx);
      EXPECT_LE(out.h_T, prev_h + 1e-12);
      EXPECT_LE(out.lambda, prev_lambda + 1e-12);
      EXPECT_NEAR(out.lambda, blend_lambda(out.h_T, p.delta_m), 1e-12);
      if (out.h_T > 0 && out.h_T < 1e-2) {
        EXPECT_LT(out.lambda, 0.1);
      }
      if (out.h_T <= 0) {
        crossed = true;
        // v_safe = v_b = 0 exactly.
        for (int i = 0; i < 4; ++i) EXPECT_EQ(out.v_safe[i], 0.0);
        EXPECT_EQ(out.lambda, 0.0);
        EXPECT_EQ(out.backup_active, 1);
      } else {
        EXPECT_NEAR(out.v_safe[0], out.lambda * 1.0, 1e-12);
      }
      prev_lambda = out.lambda;
      prev_h = out.h_T;
    }
    EXPECT_TRUE(crossed);
    if (!robust) {
      const auto out = run_once(f, 1.0);
      EXPECT_NEAR(out.h_T, 1.0 - 0.45, 1e-9);
    }
  }
}

TEST(Blend, EndStateOutsideTheBackupSetGivesNegativeBarrier) {
  Fixture fx;
  filters::BackupParams p;
  p.horizon_s = 0.2;  // too short to stop from 8 m/s (tau = 0.3 s): |v(T)| > 0.5 m/s
  BackupFilter f(p, fx.pred(), fx.unc, 0.01);
  const auto out = run_once(f, 100.0, {0, 0, 0, 0, 8, 0});
  EXPECT_LT(out.h_T, 0.0);
  EXPECT_EQ(out.lambda, 0.0);
}

// Sound mode with the paper's lambda at 0 (the end state outside S_b, as above): its first
// candidate is the lambda = 0 one, so nothing accepted costs two flows (the pure backup and
// that candidate), not three, and the h_T reported is that candidate's.
TEST(Blend, SoundModeEvaluatesTheLambdaZeroCandidateOnce) {
  Fixture fx;
  filters::BackupParams p;
  p.horizon_s = 0.2;
  p.mode = "sound";
  p.sound_fallback = "backup";
  BackupFilter f(p, fx.pred(), fx.unc, 0.01);
  const std::vector<double> x = {0, 0, 0, 0, 8, 0};
  const auto out = run_once(f, 100.0, x);
  EXPECT_EQ(out.lambda, 0.0);
  EXPECT_EQ(f.flows_last_tick(), 2);
  double v_b[4];
  f.predictor().backup_velocity(x.data(), v_b);
  const Cloud wall = Cloud::wall_x(100.0, 0, 0, 2.0, 0.1);
  const double h0 = f.evaluate(x.data(), v_b, 0.01, wall.abi(), false).h_T;
  EXPECT_LT(h0, 0.0);
  EXPECT_EQ(out.h_T, h0);
}

// sound_lambda_start "reserve": Eq. 23 on h_T - sound_tolerance_m, so lambda -> 0 as h_T ->
// the reserve. Approaching a wall at 3 m/s with a 0.3 m reserve, the paper's lambda (on h_T
// alone) is rejected where h_T is below the reserve, and bisection evaluates more flows; the
// reserve's first candidate is accepted there with the lambda of the shifted h_T. It is
// never above the paper's start, and it never costs more flows.
TEST(Blend, SoundReserveStartShiftsTheBarrierByTheReserve) {
  Fixture fx;
  int fewer = 0;
  for (double wx = 0.6; wx < 4.0; wx += 0.05) {
    filters::BackupParams p;
    p.mode = "sound";
    p.sound_fallback = "backup";
    p.sound_tolerance_m = 0.3;
    BackupFilter paper(p, fx.pred(), fx.unc, 0.01);
    p.sound_lambda_start = "reserve";
    BackupFilter reserve(p, fx.pred(), fx.unc, 0.01);
    const std::vector<double> x = {0, 0, 0, 3, 0, 0};  // at 3 m/s towards the wall
    const Cloud wall = Cloud::wall_x(wx, 0, 0, 2.0, 0.1);
    const double h = paper.evaluate(x.data(), nullptr, 0.0, wall.abi()).h_T;
    run_once(paper, wx, x);
    const int fa = paper.flows_last_tick();
    const auto b = run_once(reserve, wx, x);
    const int fb = reserve.flows_last_tick();
    EXPECT_LE(b.lambda, filters::blend_lambda(h - 0.3, p.delta_m)) << wx;
    EXPECT_LE(fb, fa) << wx;
    if (fb == 2) {  // the first candidate was accepted
      EXPECT_EQ(b.lambda, filters::blend_lambda(h - 0.3, p.delta_m)) << wx;
    }
    if (h < 0.3) {
      EXPECT_EQ(b.lambda, 0.0) << wx;
    }
    if (fb < fa) ++fewer;
  }
  std::cout << "walls where the reserve start took fewer flows: " << fewer << " of 68\n";
  EXPECT_GT(fewer, 3);  // measured 7
}

// The nominal barrier minimum with queries skipped by the Lipschitz bound (exact_steps =
// false, every tick whose trajectory is not written) is bit for bit the minimum over every
// step's query, and it makes fewer queries. Clouds: random ones, and adversarial ones with
// 1-4 points a few cm from the trajectory at random steps (near-tangent dips anywhere in a
// chunk, several competing), starting at up to 5 m/s; a bound even half too loose fails here.
TEST(Blend, PrunedNominalMinimumEqualsEveryStepsMinimum) {
  struct Counting {
    const cavern_obstacles* inner;
    size_t queries = 0;
    cavern_obstacles abi{};
  };
  Fixture fx;
  filters::BackupParams p;
  BackupFilter f(p, fx.pred(), fx.unc, 0.01);
  filters::BackupParams pg = p;  // and with a margin that grows along the trajectory
  pg.flown_margin_per_m = 0.1;
  BackupFilter g(pg, fx.pred(), fx.unc, 0.01);
  const filters::Predictor pred = fx.pred();
  const double inflate = 0.45;  // point mass radius 0.25 + hard margin 0.2
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  size_t exact_queries = 0, pruned_queries = 0;
  int lower = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const std::vector<double> x = {3 * u(rng), 3 * u(rng), 3 * u(rng),
                                   5 * u(rng), 5 * u(rng), 2 * u(rng)};
    const double v_hold[4] = {5 * u(rng), 5 * u(rng), u(rng), 0};
    const bool held = trial % 2 == 1;
    std::vector<double> pts;
    if (trial % 3 == 0) {
      const int n = 20 + trial % 200;
      const double spread = 1 + 4 * (trial % 5);
      for (int i = 0; i < 3 * n; ++i) pts.push_back(spread * u(rng));
    } else {
      filters::NominalTrajectory t;
      pred.integrate(x.data(), held ? v_hold : nullptr, held ? 0.01 : 0.0,
                     (held ? 0.01 : 0.0) + p.horizon_s, f.step(), t);
      const int dips = 1 + int(4 * u01(rng));
      for (int d = 0; d < dips; ++d) {
        const size_t k = size_t(u01(rng) * double(t.steps + 1)) % (t.steps + 1);
        Eigen::Vector3d dir(u(rng), u(rng), u(rng));
        dir.normalize();
        const double r = inflate + 0.1 * u01(rng);
        for (int a = 0; a < 3; ++a) pts.push_back(t.state(k)[a] + r * dir[a]);
      }
    }
    Cloud cloud(std::move(pts));
    Counting c{cloud.abi()};
    c.abi = *cloud.abi();
    c.abi.ctx = &c;
    c.abi.nearest = [](void* ctx, const double* q, size_t* i) {
      auto* cc = static_cast<Counting*>(ctx);
      ++cc->queries;
      return cc->inner->nearest(cc->inner->ctx, q, i);
    };
    const double* v = held ? v_hold : nullptr;
    c.queries = 0;
    const auto a = f.evaluate(x.data(), v, 0.01, &c.abi, true);
    exact_queries += c.queries;
    c.queries = 0;
    const auto b = f.evaluate(x.data(), v, 0.01, &c.abi, false);
    pruned_queries += c.queries;
    EXPECT_EQ(a.h_min, b.h_min) << "trial " << trial;
    EXPECT_EQ(a.h_T, b.h_T) << "trial " << trial;
    const auto ga = g.evaluate(x.data(), v, 0.01, &c.abi, true);
    const auto gb = g.evaluate(x.data(), v, 0.01, &c.abi, false);
    EXPECT_EQ(ga.h_min, gb.h_min) << "trial " << trial;
    EXPECT_LE(ga.h_min, a.h_min) << "trial " << trial;
    if (ga.h_min < a.h_min) ++lower;
  }
  EXPECT_GT(lower, 100);  // the grown margin lowers h on trajectories that move
  EXPECT_LT(pruned_queries, exact_queries / 2);
  std::cout << "queries: " << pruned_queries << " pruned, " << exact_queries << " every step\n";
}

TEST(Blend, ParamsAreValidated) {
  const auto& t = BackupFilter::param_table();
  EXPECT_THROW(t.parse_text(R"({"mode":"fast"})"), ParamError);
  EXPECT_THROW(t.parse_text(R"({"horizon_s":-1})"), ParamError);
  EXPECT_THROW(t.parse_text(R"({"nope":1})"), ParamError);
  EXPECT_THROW(t.parse_text(R"({"model":3})"), ParamError);
  const auto p = t.parse_text(R"({"robust":true,"model":{"mass_kg":1.4}})");
  EXPECT_TRUE(p.robust);
  EXPECT_EQ(p.model["mass_kg"], 1.4);
}

// Predictor::integrate's force schedule (force_stride 3, the backup's push_shape turn): a
// schedule of equal forces is the constant force, bit for bit, and a schedule's steps apply
// in order (the force only in the second half of the steps is not the force throughout,
// and the first half's states equal the unforced run's).
TEST(Prediction, ForceScheduleAppliesStepByStep) {
  Fixture fx;
  const filters::Predictor pred = fx.pred();
  const std::vector<double> x0 = {0, 0, 1.5, 2, -1, 0};
  const double f[3] = {0.6, -0.4, 0.2}, h = 0.01, T = 1.0;
  const size_t steps = filters::steps_for(T, h);
  std::vector<double> same, late(3 * steps, 0.0);
  for (size_t k = 0; k < steps; ++k) {
    same.insert(same.end(), f, f + 3);
    if (k >= steps / 2) std::copy(f, f + 3, late.begin() + static_cast<std::ptrdiff_t>(3 * k));
  }
  filters::NominalTrajectory c, s, l, none;
  pred.integrate(x0.data(), nullptr, 0.0, T, h, c, f);
  pred.integrate(x0.data(), nullptr, 0.0, T, h, s, same.data(), steps, 3);
  pred.integrate(x0.data(), nullptr, 0.0, T, h, l, late.data(), steps, 3);
  pred.integrate(x0.data(), nullptr, 0.0, T, h, none);
  EXPECT_EQ(c.x, s.x);
  const size_t n = c.n, half = steps / 2;
  for (size_t i = 0; i < n; ++i) EXPECT_EQ(l.state(half)[i], none.state(half)[i]) << i;
  EXPECT_NE(l.final_state()[0], none.final_state()[0]);
  EXPECT_NE(l.final_state()[0], c.final_state()[0]);
}

}  // namespace
}  // namespace cavern::test
