// The backup filter's sampled closed-loop tube (tube = "sampled", backup_filter.hpp): what it
// is narrower than, what it covers and what it misses. It is a heuristic, so the coverage
// test measures escapes of random closed-loop runs and bounds them, beside a "tube" made of
// the nominal run alone, which the same runs leave by far (the check can fail).
#include <gtest/gtest.h>

#include <random>

#include "filter_test_util.hpp"
#include "filters/backup/backup_filter.hpp"

namespace cavern::test {
namespace {

constexpr double kDeg = M_PI / 180;
const cavern_uncertainty kUnc{0.05, 0.05, 0.5 * kDeg, 1.0 * kDeg, 1.0};

filters::Predictor predictor(QuadOwned& q, StopHoverOwned& bk) {
  return {VehicleRef(vehicle_ref(q)), BackupRef(backup_ref(bk))};
}

// One decision from x with a wall far away (x = 40 m): the filter keeps its tube.
void decide(filters::BackupFilter& f, std::vector<double>& x) {
  static const Cloud far = Cloud::wall_x(40.0, 0, 1.5, 2.0, 0.5);
  const double v_in[4] = {0, 0, 0, 0};
  cavern_filter_input in{0.0, x.data(), static_cast<uint32_t>(x.size()), v_in, far.abi()};
  cavern_filter_output out = fresh_output();
  f.filter(in, out);
}

double width(const filters::IntervalFlow& b, size_t k, int a) {
  return b.point_box[k * 6 + 3 + a] - b.point_box[k * 6 + a];
}

filters::BackupParams robust(const char* tube) {
  filters::BackupParams p;
  p.robust = true;
  p.tube = tube;
  return p;
}

// The open-loop interval tube grows like (F/m) t^2 / 2 under the force box; the closed loop
// holds the drift to the velocity loop's steady-state error, so the sampled tube is much
// narrower, and still wider than the estimate box alone.
TEST(SampledTube, NarrowerThanTheOpenLoopIntervalTube) {
  for (double v0 : {0.0, 3.0}) {
    QuadOwned q;
    StopHoverOwned bk;
    std::vector<double> x(16);
    const double p0[3] = {0, 0, 1.5};
    q.model().hover_state(p0, 0.0, x.data());
    x[3] = v0;
    filters::BackupFilter fi(robust("interval"), predictor(q, bk), kUnc, 0.01);
    filters::BackupFilter fs(robust("sampled"), predictor(q, bk), kUnc, 0.01);
    decide(fi, x);
    decide(fs, x);
    ASSERT_TRUE(fi.boxes().ok);
    ASSERT_TRUE(fs.boxes().ok);
    const size_t T = fs.nominal().steps;
    ASSERT_EQ(T, 150u);
    for (int a = 0; a < 3; ++a) {
      std::printf("v0 %.0f m/s axis %d: width at 1.5 s interval %.3f m, sampled %.3f m\n", v0, a,
                  width(fi.boxes(), T, a), width(fs.boxes(), T, a));
      EXPECT_LT(width(fs.boxes(), T, a), 0.6 * width(fi.boxes(), T, a));
      EXPECT_GT(width(fs.boxes(), T, a), 2 * kUnc.position_m + 0.1);
    }
    // Every box holds the nominal position, and the segment boxes hold the point boxes.
    for (size_t k = 0; k < T; ++k)
      for (int a = 0; a < 3; ++a) {
        const double* pb = &fs.boxes().point_box[k * 6];
        const double* sb = &fs.boxes().seg_box[k * 6];
        EXPECT_LE(pb[a], fs.nominal().state(k)[a]);
        EXPECT_GE(pb[3 + a], fs.nominal().state(k)[a]);
        EXPECT_LE(sb[a], pb[a]);
        EXPECT_GE(sb[3 + a], pb[3 + a]);
      }
  }
}

// Random closed-loop runs of the true loop (the controller fed its own state, the plant at
// 1 ms): initial states uniform in the estimate box, forces piecewise constant with random
// levels in the force box and random hold times (0.1-0.5 s, like the scenarios' 0.5 s
// correlation). Escape = how far a run's position at a control tick lies outside the box.
struct Escapes {
  int runs_out = 0;
  double worst = 0;
};

Escapes escapes(bool nominal_only, double v0, bool integral, int runs) {
  plugins::Quadrotor16Params qp;
  if (integral) {
    qp.gain_v_i = 0.3;
    qp.gain_vz_i = 1.5;
  }
  QuadOwned q{plugins::Quadrotor16Model(qp)};
  StopHoverOwned bk;
  const size_t n = static_cast<size_t>(q.model().state_dim());
  std::vector<double> x(n);
  const double p0[3] = {0, 0, 1.5};
  q.model().hover_state(p0, 0.0, x.data());
  x[3] = v0;
  filters::BackupFilter f(robust("sampled"), predictor(q, bk), kUnc, 0.01);
  decide(f, x);
  const filters::IntervalFlow boxes = f.boxes();
  const filters::NominalTrajectory nom = f.nominal();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1), hold(0.1, 0.5);
  Escapes e;
  for (int r = 0; r < runs; ++r) {
    Plant plant(vehicle_ref(q), 0.001, 0.01);
    plant.x() = x;
    const double b[4] = {kUnc.position_m, kUnc.velocity_mps, kUnc.attitude_rad, kUnc.rate_radps};
    for (int i = 0; i < 12; ++i) plant.x()[i] += b[i / 3] * (r < 8 ? ((r >> (i % 3)) & 1 ? 1 : -1) : u(rng));
    double d[3], next = 0;
    double worst = 0;
    for (size_t k = 0; k <= nom.steps; ++k) {
      const double* p = plant.x().data();
      for (int a = 0; a < 3; ++a) {
        const double lo = nominal_only ? nom.state(k)[a] - kUnc.position_m : boxes.point_box[k * 6 + a];
        const double hi =
            nominal_only ? nom.state(k)[a] + kUnc.position_m : boxes.point_box[k * 6 + 3 + a];
        worst = std::max({worst, lo - p[a], p[a] - hi});
      }
      if (k == nom.steps) break;
      const double t = static_cast<double>(k) * 0.01;
      if (t >= next) {
        for (double& di : d) di = kUnc.max_force_n * (u(rng) > 0 ? 1 : -1) * std::sqrt(std::fabs(u(rng)));
        next = t + hold(rng);
      }
      double vb[4];
      f.predictor().backup_velocity(plant.x().data(), vb);
      plant.step(vb, d);
    }
    if (worst > 0) ++e.runs_out;
    e.worst = std::max(e.worst, worst);
  }
  return e;
}

TEST(SampledTube, RandomClosedLoopRunsStayNearlyInside) {
  for (bool integral : {false, true})
    for (double v0 : {0.0, 3.0}) {
      const Escapes s = escapes(false, v0, integral, 200);
      const Escapes n = escapes(true, v0, integral, 200);
      std::printf(
          "%s, from %.0f m/s: sampled tube left by %d of 200 runs (worst %.4f m); nominal "
          "point +- position bound left by %d (worst %.3f m)\n",
          integral ? "integral action" : "no integral", v0, s.runs_out, s.worst, n.runs_out,
          n.worst);
      // Not an enclosure: a few runs may leave it, by little.
      EXPECT_LE(s.runs_out, 10);
      EXPECT_LT(s.worst, 0.03);
      // The same check fails for a tube without the corner runs.
      EXPECT_GT(n.runs_out, 150);
      EXPECT_GT(n.worst, 0.2);
    }
}

}  // namespace
}  // namespace cavern::test
