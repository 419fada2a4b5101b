// Small closed loops: quadrotor16 commanded at 5 m/s straight at a wall (the cloud is the
// sampled plane x = 12 m). The backup filter stops it, passthrough does not; the sound mode
// never ends a tick with h_T < 0 on that fixed cloud, and with its reserve not either when
// each scan re-draws the wall's range noise. Truth = the plant state (no estimate noise
// here), the prediction model = the plant.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "filter_test_util.hpp"
#include "filters/backup/backup_filter.hpp"
#include "filters/cbf_qp/cbf_qp.hpp"
#include "filters/gatekeeper/gatekeeper.hpp"
#include "filters/geofence/geofence.hpp"
#include "filters/passthrough/passthrough.hpp"

namespace cavern::test {
namespace {

constexpr double kWallX = 12.0;
constexpr double kRadius = 0.25;

struct RunStats {
  double min_clearance = INFINITY;  // to the true plane, minus the radius
  double min_h_T = INFINITY;
  double max_speed = 0;
  double final_x = 0;
  double final_speed = 0;
  bool collided = false;
  int ticks_negative = 0;
};

// The wall's points as a LIDAR scan would give them: each moved along x by a Gaussian range
// noise of standard deviation sigma, drawn afresh for each scan (Box-Muller on a hash of
// the scan and point index, so the same on every platform).
std::vector<double> noisy_wall(const Cloud& wall, double sigma, int scan) {
  std::vector<double> p = wall.points();
  auto uniform = [](uint64_t h) {  // (0, 1]
    h = (h ^ (h >> 33)) * 0xff51afd7ed558ccdULL;
    h = (h ^ (h >> 33)) * 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return (static_cast<double>(h >> 11) + 1.0) * 0x1.0p-53;
  };
  for (size_t i = 0; i < p.size(); i += 3) {
    const uint64_t key = (static_cast<uint64_t>(scan) << 32) ^ (2 * i);
    const double u1 = uniform(key), u2 = uniform(key + 1);
    p[i] += sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
  }
  return p;
}

// Flies from hover at (x0, 0, 1.5) under the command (vx_in, 0, 0) through the filter, with
// force_x N along +x (towards the wall) until force_until and force_after N from then on
// (until force_after_until, none after that).
// With range_noise > 0 the wall is re-drawn every 0.1 s (noisy_wall).
template <class Filter>
RunStats fly(Filter& filter, QuadOwned& q, double seconds, double force_x = 0.0,
             double force_until = 1e9, double x0 = 0.0, double vx_in = 5.0,
             double force_after = 0.0, double range_noise = 0.0, double force_after_until = 1e9) {
  const Cloud wall = Cloud::wall_x(kWallX, 0, 1.5, 3.0, 0.15);
  std::optional<Cloud> noisy;
  const Cloud* cloud = &wall;
  Plant plant(vehicle_ref(q), 0.001, 0.01);
  const double p0[3] = {x0, 0, 1.5};
  q.model().hover_state(p0, 0.0, plant.x().data());
  const double v_in[4] = {vx_in, 0, 0, 0};
  RunStats st;
  const int ticks = static_cast<int>(seconds / 0.01);
  std::vector<cavern_traj_sample> traj(64);
  for (int k = 0; k < ticks; ++k) {
    if (range_noise > 0 && k % 10 == 0) {  // (a Cloud's ABI view points at it: in place)
      noisy.emplace(noisy_wall(wall, range_noise, k / 10));
      cloud = &*noisy;
    }
    auto& x = plant.x();
    cavern_filter_input in{k * 0.01, x.data(), static_cast<uint32_t>(x.size()), v_in,
                           cloud->abi()};
    cavern_filter_output out = fresh_output(&traj);
    filter.filter(in, out);
    if (std::isfinite(out.h_T)) {
      st.min_h_T = std::min(st.min_h_T, out.h_T);
      if (out.h_T < 0) ++st.ticks_negative;
    }
    const double tk = k * 0.01;
    const double d[3] = {tk < force_until         ? force_x
                         : tk < force_after_until ? force_after
                                                  : 0.0,
                         0, 0};
    plant.step(out.v_safe, d);
    const double c = kWallX - x[0] - kRadius;
    st.min_clearance = std::min(st.min_clearance, c);
    if (c < 0) st.collided = true;
    const double sp = std::hypot(x[3], x[4], x[5]);
    st.max_speed = std::max(st.max_speed, sp);
    st.final_speed = sp;
    st.final_x = x[0];
  }
  return st;
}

filters::Predictor quad_predictor(QuadOwned& q, StopHoverOwned& bk) {
  return {VehicleRef(vehicle_ref(q)), BackupRef(backup_ref(bk))};
}
const cavern_uncertainty kUnc{0.05, 0.05, 0.5 * M_PI / 180, 1.0 * M_PI / 180, 1.0};

// 6 s of fly() with a fresh quadrotor16 behind the backup filter with params p; the rest of
// fly()'s arguments (the force) follow.
template <class... FlyArgs>
RunStats dash(const filters::BackupParams& p, FlyArgs... fly_args) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
  return fly(f, q, 6.0, fly_args...);
}

TEST(ClosedLoop, PassthroughHitsTheWall) {
  QuadOwned q;
  plugins::Passthrough f({}, nullptr);
  const auto st = fly(f, q, 6.0);
  EXPECT_TRUE(st.collided);
  EXPECT_GT(st.max_speed, 4.5);
}

TEST(ClosedLoop, BackupNominalStopsAtTheWall) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupFilter f(filters::BackupParams{}, quad_predictor(q, bk), kUnc, 0.01);
  const auto st = fly(f, q, 8.0);
  std::printf(
      "backup paper nominal: min clearance %.3f m, max speed %.2f, final x %.2f, "
      "min h_T %.4f, ticks with h_T<0: %d\n",
      st.min_clearance, st.max_speed, st.final_x, st.min_h_T, st.ticks_negative);
  EXPECT_FALSE(st.collided);
  EXPECT_GT(st.min_clearance, 0.1);
  EXPECT_LT(st.final_speed, 0.3);
  EXPECT_GT(st.max_speed, 2.0);
}

TEST(ClosedLoop, BackupRobustStopsAtTheWallUnderDisturbance) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.robust = true;
  filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
  // 1 N pushing towards the wall during the approach. (A constant push forever cannot be
  // held: stop_hover's P velocity loop drifts ~0.34 m/s under 1 N, S_b is not invariant.)
  const auto st = fly(f, q, 8.0, 1.0, 2.0);
  std::printf(
      "backup paper robust (1 N towards the wall): min clearance %.3f m, max speed "
      "%.2f, final x %.2f, min h_T %.4f\n",
      st.min_clearance, st.max_speed, st.final_x, st.min_h_T);
  EXPECT_FALSE(st.collided);
  EXPECT_GT(st.min_clearance, 0.2);
}

// gust's situation: hovering 0.5 m (sphere surface) from the wall, commanded to stay, under a
// constant 1 N towards it, with the integral action of the disturbed scenarios. The robust
// filter is in its backup throughout (its box reaches the wall), so the backup policy flies.
// Stop and hover lets the force push the vehicle to within 0.16 m of the wall and leaves it
// there once the integral has caught the force; the retreat (back away while the centre is
// nearer than 1 m, the default 0.25 m/s) holds it at 0.27 m and then flies it back out.
TEST(ClosedLoop, RetreatHoldsTheHoverOffAWallThatStopAndHoverDriftsTowards) {
  plugins::Quadrotor16Model::Params qp;
  qp.gain_v_i = 0.3;
  qp.gain_vz_i = 1.5;
  RunStats st[2];
  double final_clearance[2];
  for (int retreat = 0; retreat < 2; ++retreat) {
    QuadOwned q{plugins::Quadrotor16Model(qp)};
    plugins::StopHover::Params bp;
    bp.retreat_distance_m = retreat ? 1.0 : 0.0;
    StopHoverOwned bk{plugins::StopHover(bp)};
    filters::BackupParams p;
    p.robust = true;
    filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
    st[retreat] = fly(f, q, 8.0, 1.0, 1e9, kWallX - kRadius - 0.5, 0.0);
    final_clearance[retreat] = kWallX - kRadius - st[retreat].final_x;
    std::printf("%s under 1 N towards the wall: min clearance %.3f m, final %.3f m\n",
                retreat ? "retreat" : "stop and hover", st[retreat].min_clearance,
                final_clearance[retreat]);
  }
  EXPECT_FALSE(st[0].collided);
  EXPECT_LT(st[0].min_clearance, 0.2);
  EXPECT_LT(final_clearance[0], 0.2);
  EXPECT_FALSE(st[1].collided);
  EXPECT_GE(st[1].min_clearance, 0.2);
  EXPECT_GT(st[1].min_clearance, st[0].min_clearance + 0.1);
  EXPECT_GT(final_clearance[1], 0.5);
}

// The paper cave's contacts (session 13): an approach against the force winds the integral
// towards the wall (the vehicle lags its command), then the force turns towards the wall as
// the filter stops the vehicle. The band freezes the wound integral while the braking error is
// large, so it keeps tilting the vehicle towards the wall; integral_unwind discharges it.
// The nominal backup with the force observer (the cave's filter), commanded at 3 m/s from 12 m
// out, 1 N against the approach for 2.5 s, then 1 N towards the wall.
TEST(ClosedLoop, IntegralUnwindKeepsTheStopOffTheWallWhenTheForceTurns) {
  RunStats st[2];
  for (int unwind = 0; unwind < 2; ++unwind) {
    plugins::Quadrotor16Model::Params qp;
    qp.gain_v_i = 0.3;
    qp.gain_vz_i = 1.5;
    qp.integral_unwind = unwind == 1;
    QuadOwned q{plugins::Quadrotor16Model(qp)};
    StopHoverOwned bk;
    filters::BackupParams p;
    p.force_observer_s = 0.5;
    filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
    st[unwind] = fly(f, q, 10.0, -1.0, 2.5, 0.0, 3.0, 1.0);
    std::printf("%s: min clearance %.3f m, final x %.2f, min h_T %.4f\n",
                unwind ? "unwind" : "frozen integral", st[unwind].min_clearance,
                st[unwind].final_x, st[unwind].min_h_T);
  }
  // Frozen: once stopped, the integral's 0.08 rad and the force need a 0.85 m/s error from
  // the P term, beyond the band, so the integral never moves again and the vehicle drifts
  // through the wall (-1.76 m measured). Unwound: it stops 0.095 m off the wall.
  EXPECT_TRUE(st[0].collided);
  EXPECT_FALSE(st[1].collided);
  EXPECT_GT(st[1].min_clearance, 0.05);
}

TEST(ClosedLoop, SoundModeNeverEndsATickWithNegativeBarrier) {
  // The invariant holds by construction for the nominal flow (the plant follows the model).
  // In robust mode each tick starts a fresh box around the new estimate, which need not lie
  // in the previous tick's tube; with the commitment (sound_fallback "committed", the
  // default) the committed tail is the certificate then, and on this fixed cloud h_T never
  // ends a tick below 0. Without it (sound_fallback "backup") it does.
  struct Case {
    bool robust;
    const char* fallback;
  };
  int negative[3] = {0, 0, 0};
  const Case cases[3] = {{false, "committed"}, {true, "committed"}, {true, "backup"}};
  for (int c = 0; c < 3; ++c) {
    QuadOwned q;
    StopHoverOwned bk;
    filters::BackupParams p;
    p.mode = "sound";
    p.robust = cases[c].robust;
    p.sound_fallback = cases[c].fallback;
    filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
    const auto st = fly(f, q, 8.0);
    std::printf(
        "backup sound %s, fallback %s: min clearance %.3f m, max speed %.2f, min h_T %.4f, "
        "ticks with h_T<0: %d, tail ticks %ld\n",
        cases[c].robust ? "robust" : "nominal", cases[c].fallback, st.min_clearance,
        st.max_speed, st.min_h_T, st.ticks_negative, f.tail_ticks());
    negative[c] = st.ticks_negative;
    EXPECT_FALSE(st.collided);
  }
  EXPECT_EQ(negative[0], 0);
  EXPECT_EQ(negative[1], 0);
  EXPECT_GT(negative[2], 10);  // measured 41 of 800 (min h_T -0.025 m)
}

// Each scan draws the wall's range noise afresh, so a new scan can bring a point nearer than
// any the committed certificate was checked against: a certificate holds for the cloud it
// was checked on. sound_tolerance_m is the reserve that absorbs the change. The scenarios'
// 3 cm Gaussian range noise: with the default 1 cm reserve ticks end with h_T < 0; with 10 cm
// none does (on the scenarios: README, session 19).
TEST(ClosedLoop, SoundToleranceAbsorbsTheRangeNoiseOfNewScans) {
  int negative[2] = {0, 0};
  const double tol[2] = {0.01, 0.1};
  for (int c = 0; c < 2; ++c) {
    QuadOwned q;
    StopHoverOwned bk;
    filters::BackupParams p;
    p.mode = "sound";
    p.robust = true;
    p.sound_tolerance_m = tol[c];
    filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
    const auto st = fly(f, q, 8.0, 0.0, 1e9, 0.0, 5.0, 0.0, 0.03);
    std::printf(
        "backup sound robust, reserve %.2f m, range noise 0.03 m: min clearance %.3f m, "
        "max speed %.2f, min h_T %.4f, ticks with h_T<0: %d\n",
        tol[c], st.min_clearance, st.max_speed, st.min_h_T, st.ticks_negative);
    negative[c] = st.ticks_negative;
    EXPECT_FALSE(st.collided);
    EXPECT_GT(st.max_speed, 0.5);
  }
  EXPECT_GT(negative[0], 0);   // measured 207 of 800 ticks (min h_T -0.034 m)
  EXPECT_EQ(negative[1], 0);   // min h_T +0.057 m
}

// horizon_end = "settled": the trajectory ends once the nominal has settled in S_b. From
// hover it is a single point; from 3 m/s it is shorter than the fixed 1.5 s and ends settled
// (from 5 m/s the nominal is not settled within 1.5 s: h_b 0.88 at the end).
TEST(ClosedLoop, SettledHorizonEndsWhereTheNominalSettles) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams fixed, settled;
  settled.horizon_end = "settled";
  Cloud wall = Cloud::wall_x(kWallX, 0, 1.5, 3.0, 0.15);
  std::vector<double> x(16);
  const double p0[3] = {0, 0, 1.5};
  q.model().hover_state(p0, 0.0, x.data());
  filters::BackupFilter ff(fixed, quad_predictor(q, bk), kUnc, 0.01),
      fs(settled, quad_predictor(q, bk), kUnc, 0.01);
  const double v_in[4] = {5, 0, 0, 0};
  auto decide = [&](filters::BackupFilter& f) {
    cavern_filter_input in{0.0, x.data(), 16, v_in, wall.abi()};
    cavern_filter_output out = fresh_output();
    f.filter(in, out);
    return out;
  };
  decide(ff);
  decide(fs);
  EXPECT_EQ(ff.nominal().steps, 150u);
  EXPECT_EQ(fs.nominal().steps, 0u);
  x[3] = 3.0;  // 3 m/s towards the wall, level
  decide(ff);
  const cavern_filter_output out = decide(fs);
  EXPECT_EQ(ff.nominal().steps, 150u);
  EXPECT_GT(fs.nominal().steps, 50u);
  EXPECT_LT(fs.nominal().steps, 150u);
  EXPECT_GE(fs.predictor().backup_set(fs.nominal().final_state()), settled.settled_h_b);
  EXPECT_LT(fs.predictor().backup_set(fs.nominal().state(fs.nominal().steps - 1)),
            settled.settled_h_b);
  EXPECT_TRUE(std::isfinite(out.h_T));
}

// The robust filter with a settled end under the same 1 N push: still no collision and at
// least 0.2 m, and it gets nearer the wall than with the fixed horizon (whose boxes keep
// growing after the stop). The sound mode's invariant holds with it too.
// The robust filter (params p, robust on) pushed towards the wall by 1 N for the first 2 s.
RunStats robust_pushed(filters::BackupParams p) {
  QuadOwned q;
  StopHoverOwned bk;
  p.robust = true;
  filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
  return fly(f, q, 8.0, 1.0, 2.0);
}

TEST(ClosedLoop, SettledHorizonRobustIsSafeAndLessConservative) {
  filters::BackupParams settled;
  settled.horizon_end = "settled";
  const RunStats st[2] = {robust_pushed({}), robust_pushed(settled)};
  std::printf("robust, 1 N towards the wall: min clearance %.3f m (fixed T) vs %.3f m (settled)\n",
              st[0].min_clearance, st[1].min_clearance);
  EXPECT_FALSE(st[1].collided);
  EXPECT_GT(st[1].min_clearance, 0.2);
  EXPECT_LT(st[1].min_clearance, st[0].min_clearance - 0.3);

  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.mode = "sound";
  p.horizon_end = "settled";
  filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
  const auto ss = fly(f, q, 8.0);
  EXPECT_EQ(ss.ticks_negative, 0);
  EXPECT_FALSE(ss.collided);
}

// The sampled closed-loop tube under the same 1 N push: no collision, at least 0.2 m, and
// much nearer the wall than the open-loop interval tube lets the vehicle get. (A push held
// for the whole run drifts it into the wall at ~0.7 m/s, tube or not: stop_hover without
// integral action cannot hold a hover under a constant force, see above.)
TEST(ClosedLoop, SampledTubeIsSafeAndLessConservative) {
  filters::BackupParams sampled;
  sampled.tube = "sampled";
  const RunStats st[2] = {robust_pushed({}), robust_pushed(sampled)};
  std::printf(
      "robust, 1 N towards the wall for 2 s: min clearance %.3f m (interval) vs %.3f m "
      "(sampled), max speed %.2f vs %.2f m/s\n",
      st[0].min_clearance, st[1].min_clearance, st[0].max_speed, st[1].max_speed);
  EXPECT_FALSE(st[1].collided);
  EXPECT_GT(st[1].min_clearance, 0.2);
  EXPECT_LT(st[1].min_clearance, st[0].min_clearance - 0.3);
}

// The force observer (force_observer_s): hovering under a constant force, the estimate
// converges to it (truth = the plant, no estimate noise here; the prediction model is the
// plant, so what is left is the 10 ms left Riemann sum of the velocity rate).
TEST(ClosedLoop, ForceObserverEstimatesAConstantForce) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.force_observer_s = 0.5;
  filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
  Cloud far = Cloud::wall_x(40.0, 0, 1.5, 3.0, 0.5);
  Plant plant(vehicle_ref(q), 0.001, 0.01);
  const double p0[3] = {0, 0, 1.5};
  q.model().hover_state(p0, 0.0, plant.x().data());
  const double v_in[4] = {0, 0, 0, 0}, d[3] = {0.8, -0.5, 0.3};
  for (int k = 0; k < 150; ++k) {
    cavern_filter_input in{k * 0.01, plant.x().data(), 16, v_in, far.abi()};
    cavern_filter_output out = fresh_output();
    f.filter(in, out);
    if (k < 50) {
      EXPECT_EQ(f.force_estimate()[0], 0.0) << "window not full at tick " << k;
    }
    plant.step(out.v_safe, d);
  }
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(f.force_estimate()[a], d[a], 0.02) << "axis " << a;
  // clamped to the declared bound (1 N per axis)
  filters::BackupFilter g(p, quad_predictor(q, bk), kUnc, 0.01);
  q.model().hover_state(p0, 0.0, plant.x().data());
  const double big[3] = {3.0, 0, 0};
  for (int k = 0; k < 150; ++k) {
    cavern_filter_input in{k * 0.01, plant.x().data(), 16, v_in, far.abi()};
    cavern_filter_output out = fresh_output();
    g.filter(in, out);
    plant.step(out.v_safe, big);
  }
  EXPECT_EQ(g.force_estimate()[0], 1.0);
}

// The window's alignment: a force step at tick 100 is seen in proportion to the part of the
// window it covers (a ring slot off by one would be 0.016 N off at tick 125); and calls
// skipped during the ramp (an earlier filter of the chain failing) do not bias it.
TEST(ClosedLoop, ForceObserverWindowFollowsAForceStep) {
  for (bool skip : {false, true}) {
    QuadOwned q;
    StopHoverOwned bk;
    filters::BackupParams p;
    p.force_observer_s = 0.5;
    filters::BackupFilter f(p, quad_predictor(q, bk), kUnc, 0.01);
    Cloud far = Cloud::wall_x(40.0, 0, 1.5, 3.0, 0.5);
    Plant plant(vehicle_ref(q), 0.001, 0.01);
    const double p0[3] = {0, 0, 1.5};
    q.model().hover_state(p0, 0.0, plant.x().data());
    const double v_in[4] = {0, 0, 0, 0};
    double at125 = NAN, at160 = NAN;
    for (int k = 0; k <= 160; ++k) {
      const double d[3] = {k >= 100 ? 0.8 : 0.0, 0, 0};
      if (!(skip && (k == 110 || k == 111 || k == 130))) {
        cavern_filter_input in{k * 0.01, plant.x().data(), 16, v_in, far.abi()};
        cavern_filter_output out = fresh_output();
        f.filter(in, out);
        if (k == 125) at125 = f.force_estimate()[0];
        if (k == 160) at160 = f.force_estimate()[0];
      }
      plant.step(v_in, d);
    }
    std::printf("force step 0 -> 0.8 N at tick 100%s: estimate %.4f N at tick 125, %.4f at 160\n",
                skip ? ", calls 110, 111, 130 skipped" : "", at125, at160);
    EXPECT_NEAR(at125, 0.8 * 25 / 50, skip ? 0.02 : 0.006);
    EXPECT_NEAR(at160, 0.8, 0.01);
  }
}

// force_observer_use: "estimate" predicts under the estimated force only, "min" takes the
// lower h_T of that and the force-free prediction, so it is never more optimistic than the
// nominal filter: equal to it when the force points away from the wall, equal to
// "estimate" when it pushes towards it.
TEST(ClosedLoop, ForceObserverMinIsNeverMoreOptimisticThanNominal) {
  for (double sign : {1.0, -1.0}) {
    QuadOwned q;
    StopHoverOwned bk;
    filters::BackupParams pn, pe, pm;
    pe.force_observer_s = pm.force_observer_s = 0.5;
    pe.force_observer_use = "estimate";
    filters::BackupFilter nom(pn, quad_predictor(q, bk), kUnc, 0.01),
        est(pe, quad_predictor(q, bk), kUnc, 0.01), mn(pm, quad_predictor(q, bk), kUnc, 0.01);
    Cloud wall = Cloud::wall_x(kWallX, 0, 1.5, 3.0, 0.15);
    Plant plant(vehicle_ref(q), 0.001, 0.01);
    const double p0[3] = {0, 0, 1.5};
    q.model().hover_state(p0, 0.0, plant.x().data());
    const double v_in[4] = {0, 0, 0, 0}, d[3] = {sign * 0.8, 0, 0};
    for (int k = 0; k < 100; ++k) {  // hover 12 m from the wall: lambda = 1, v_safe = 0
      cavern_filter_input in{k * 0.01, plant.x().data(), 16, v_in, wall.abi()};
      cavern_filter_output o1 = fresh_output(), o2 = fresh_output();
      est.filter(in, o1);
      mn.filter(in, o2);
      plant.step(v_in, d);
    }
    ASSERT_NEAR(est.force_estimate()[0], sign * 0.8, 0.02);
    ASSERT_NEAR(mn.force_estimate()[0], sign * 0.8, 0.02);
    std::vector<double> x(16);
    const double p1[3] = {8.5, 0, 1.5};
    q.model().hover_state(p1, 0.0, x.data());
    x[3] = 3.0;  // 3 m/s towards the wall, 3.25 m from it
    const double hn = nom.evaluate(x.data(), nullptr, 0.0, wall.abi()).h_T;
    const double he = est.evaluate(x.data(), nullptr, 0.0, wall.abi()).h_T;
    const double hm = mn.evaluate(x.data(), nullptr, 0.0, wall.abi()).h_T;
    std::printf("force %+.1f N along +x: h_T nominal %.3f, estimate %.3f, min %.3f\n",
                sign * 0.8, hn, he, hm);
    // the trajectory kept is the one whose h_T counted
    const auto same = [](const filters::NominalTrajectory& a, const filters::NominalTrajectory& b) {
      return a.steps == b.steps && a.x == b.x;
    };
    if (sign > 0) {
      EXPECT_LT(he, hn - 0.05);
      EXPECT_EQ(hm, he);
      EXPECT_TRUE(same(mn.evaluated(), est.evaluated()));
    } else {
      EXPECT_GT(he, hn + 0.05);
      EXPECT_EQ(hm, hn);
      EXPECT_TRUE(same(mn.evaluated(), nom.evaluated()));
    }
    EXPECT_FALSE(same(est.evaluated(), nom.evaluated()));
  }
}

// A 1 N push towards the wall during the 5 m/s dash: the nominal filter's predictions assume
// no force, so it brakes late; with the observer they carry the push and it stops further
// from the wall.
TEST(ClosedLoop, ForceObserverBrakesEarlierUnderAPush) {
  RunStats st[2];
  for (int i = 0; i < 2; ++i) {
    filters::BackupParams p;
    p.force_observer_s = i == 1 ? 0.5 : 0.0;
    st[i] = dash(p, 1.0, 3.5);
  }
  std::printf(
      "nominal backup, 1 N towards the wall until 3.5 s: min clearance %.3f m (no observer) vs "
      "%.3f m (observer 0.5 s), min h_T %.3f vs %.3f\n",
      st[0].min_clearance, st[1].min_clearance, st[0].min_h_T, st[1].min_h_T);
  EXPECT_FALSE(st[1].collided);
  EXPECT_GT(st[1].min_clearance, st[0].min_clearance + 0.1);
  EXPECT_GT(st[1].min_clearance, 0.1);
}

// push_candidate: the 1 N force turns towards the wall (for 1.5 s) while the 5 m/s dash is
// braking, as in the paper cave (seed 1 at 1431.2 s, README). The observer's 0.5 s window lags
// the turn, so its stop runs on into the wall; predicting every candidate under the force
// box's corner along the velocity as well brakes early enough to stay off it, and at 2.0 s to
// keep the whole hard margin (0.2 m: the filter lets the vehicle creep up to it). The turn
// push (push_shape turn: from the observer's estimate towards the corner with tau 0.5 s) is
// less conservative than the corner and still stays off the wall.
TEST(ClosedLoop, PushCandidateStaysOffTheWallWhenTheForceTurnsAlongTheStop) {
  for (const double t_on : {1.8, 2.0, 2.2}) {
    RunStats st[4];
    for (int i = 0; i < 4; ++i) {
      filters::BackupParams p;
      p.force_observer_s = i == 0 ? 0.0 : 0.5;
      p.push_candidate = i >= 2;
      if (i == 3) p.push_shape = "turn";
      st[i] = dash(p, 0.0, t_on, 0.0, 5.0, 1.0, 0.0, t_on + 1.5);
    }
    std::printf(
        "1 N towards the wall from %.1f s: min clearance %.3f / %.3f / %.3f / %.3f m (nominal / "
        "observer / observer and corner push / observer and turn push), max speed %.2f / %.2f / "
        "%.2f / %.2f\n",
        t_on, st[0].min_clearance, st[1].min_clearance, st[2].min_clearance, st[3].min_clearance,
        st[0].max_speed, st[1].max_speed, st[2].max_speed, st[3].max_speed);
    EXPECT_TRUE(st[0].collided);
    for (int i : {2, 3}) {
      EXPECT_FALSE(st[i].collided) << i;
      EXPECT_GT(st[i].min_clearance, st[1].min_clearance + 0.1) << i;
    }
    if (t_on == 2.0) {
      EXPECT_TRUE(st[1].collided);
      EXPECT_GT(st[2].min_clearance, 0.2 - 1e-3);
    }
  }
}

// push_candidate is for the nominal prediction only, like the observer.
TEST(Backup, PushCandidateIsRejectedWithTheRobustFlow) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.robust = true;
  p.push_candidate = true;
  EXPECT_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01), ParamError);
}

// push_shape shapes the push candidate's force: without the candidate it would do nothing.
TEST(Backup, PushShapeNeedsThePushCandidate) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.push_shape = "turn";
  EXPECT_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01), ParamError);
  p.push_candidate = true;
  EXPECT_NO_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01));
}

TEST(ClosedLoop, PaperModeBarrierAtTicks) {
  // Records how low the paper's law lets h_T go at a tick.
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupFilter f(filters::BackupParams{}, quad_predictor(q, bk), kUnc, 0.01);
  const auto st = fly(f, q, 8.0);
  std::printf("backup paper nominal: min h_T at a tick %.5f m (%d ticks < 0)\n", st.min_h_T,
              st.ticks_negative);
  EXPECT_FALSE(st.collided);
  // The contrast to SoundModeNeverEndsATickWithNegativeBarrier: on the same run the paper's
  // law does end ticks with h_T < 0 (by a hair: the held blend steps outside).
  EXPECT_GT(st.ticks_negative, 0);
}

// The rate look-ahead (rate_lookahead_s) on the same dash: Eq. 23 on h_T extrapolated 0.2 s
// ahead at its rate over 0.1 s. It gives way earlier while h_T falls fast. With no force no
// tick ends with h_T < 0, where the paper's law has some (PaperModeBarrierAtTicks); under a
// 1 N push towards the wall until 2.5 s (through the stop; the nominal prediction does not
// know of it) the paper's law hits the wall and the look-ahead keeps h_T >= 0. A push that
// outlasts the stop drifts both into the wall (stop_hover has no integral action: see the
// retreat and observer tests). Hovering, h_T does not fall, and it is the paper's law.
TEST(ClosedLoop, RateLookaheadBrakesEarlierWhileTheBarrierFalls) {
  filters::BackupParams paper, rate;
  rate.rate_lookahead_s = 0.2;
  for (double force : {0.0, 1.0}) {
    const RunStats a = dash(paper, force, 2.5), b = dash(rate, force, 2.5);
    std::printf(
        "%.0f N until 2.5 s: paper min h_T %.4f (%d ticks < 0), clearance %.3f m; "
        "rate look-ahead min h_T %.4f (%d), clearance %.3f m\n",
        force, a.min_h_T, a.ticks_negative, a.min_clearance, b.min_h_T, b.ticks_negative,
        b.min_clearance);
    EXPECT_GT(a.ticks_negative, 0);
    EXPECT_EQ(b.ticks_negative, 0);
    EXPECT_FALSE(b.collided);
    EXPECT_EQ(a.collided, force > 0);
  }
  // hovering 1.5 m from the wall, commanded to stay: the same run with and without
  const RunStats c = dash(paper, 0.0, 1e9, kWallX - 1.5, 0.0);
  const RunStats d = dash(rate, 0.0, 1e9, kWallX - 1.5, 0.0);
  EXPECT_EQ(c.min_h_T, d.min_h_T);
  EXPECT_EQ(c.final_x, d.final_x);
}

// The flown margin (flown_margin_per_m): step k's hard margin grows by c per metre the
// trajectory has flown to it, so a stop from speed keeps more room at its end and a hover
// keeps the plain margin. The 5 m/s dash with 1 N towards the wall until 2.5 s (through the
// stop, unknown to the prediction): the paper's law hits the wall
// (RateLookaheadBrakesEarlierWhileTheBarrierFalls); with c = 0.1 the vehicle keeps the
// 0.2 m hard margin. Without the force both end at the plain margin (once stopped, the
// commanded 5 m/s creeps the hover up to h = 0, where the flown margin is nil). Hovering
// 1.5 m from the wall no predicted step is faster than flown_margin_above_mps (0.5 m/s), and
// it is the paper's law.
TEST(ClosedLoop, FlownMarginKeepsRoomAtTheEndOfAStopFromSpeed) {
  filters::BackupParams paper, flown;
  flown.flown_margin_per_m = 0.1;
  const RunStats a = dash(paper, 0.0), b = dash(flown, 0.0);
  const RunStats af = dash(paper, 1.0, 2.5), bf = dash(flown, 1.0, 2.5);
  std::printf(
      "clearance no force: paper %.3f m, flown margin %.3f m; 1 N until 2.5 s: %.3f m, "
      "%.3f m; max speed %.2f / %.2f m/s\n",
      a.min_clearance, b.min_clearance, af.min_clearance, bf.min_clearance, a.max_speed,
      b.max_speed);
  EXPECT_TRUE(af.collided);
  EXPECT_FALSE(bf.collided);
  EXPECT_GT(bf.min_clearance, 0.19);
  EXPECT_FALSE(b.collided);
  EXPECT_NEAR(b.min_clearance, a.min_clearance, 0.01);
  const RunStats c = dash(paper, 0.0, 1e9, kWallX - 1.5, 0.0);
  const RunStats d = dash(flown, 0.0, 1e9, kWallX - 1.5, 0.0);
  EXPECT_EQ(c.final_x, d.final_x);
  EXPECT_EQ(c.min_h_T, d.min_h_T);
}

TEST(Backup, FlownMarginIsForTheNominalPrediction) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.flown_margin_per_m = 0.1;
  p.robust = true;
  EXPECT_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01), ParamError);
  p.robust = false;
  EXPECT_NO_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01));
}

TEST(Backup, RateWindowMustCoverAControlPeriod) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.rate_lookahead_s = 0.2;
  p.rate_window_s = 0.001;
  EXPECT_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01), ParamError);
}

// The paper cave's closest approaches to the cloud (session 32): hovering in a passage 1.4 m
// wide, held by the backup filter under the 1 N force, the vehicle swung from wall to wall
// with geofence pushing it. Here: quadrotor16 with the cave's vehicle params (integral gains,
// integral_unwind), walls x = -0.7 and x = +0.7 (0.45 m of clearance each side in the middle,
// inside geofence's 0.5 m soft margin), starting 0.2 m from the +x wall, commanded to hover
// through geofence, under force_n along x that changes sign every 1.5 s. Returns the least
// clearance and the widest swing in x over the last 6 of 12 s.
struct PassageStats {
  double min_clearance = INFINITY;
  double late_swing = 0;
};
// quadrotor16 with the paper cave's vehicle params (integral gains, integral_unwind).
plugins::Quadrotor16Model::Params cave_quad_params() {
  plugins::Quadrotor16Model::Params qp;
  qp.gain_v_i = 0.3;
  qp.gain_vz_i = 1.5;
  qp.integral_unwind = true;
  return qp;
}
PassageStats hover_in_passage(const filters::Geofence::Params& gp, double force_n) {
  constexpr double kHalf = 0.7;
  const Cloud cloud = Cloud::passage_x(kHalf, 0, 1.5, 3.0, 0.1);
  QuadOwned q{plugins::Quadrotor16Model(cave_quad_params())};
  const filters::Geofence f(gp, kRadius, VehicleRef(vehicle_ref(q)));
  Plant plant(vehicle_ref(q), 0.001, 0.01);
  const double p0[3] = {kHalf - kRadius - 0.2, 0, 1.5};
  q.model().hover_state(p0, 0.0, plant.x().data());
  const double v_in[4] = {0, 0, 0, 0};
  PassageStats st;
  double lo = INFINITY, hi = -INFINITY;
  for (int k = 0; k < 1200; ++k) {
    auto& x = plant.x();
    cavern_filter_input in{k * 0.01, x.data(), static_cast<uint32_t>(x.size()), v_in, cloud.abi()};
    cavern_filter_output out = fresh_output();
    f.filter(in, out);
    const double d[3] = {(k / 150) % 2 == 0 ? force_n : -force_n, 0, 0};
    plant.step(out.v_safe, d);
    st.min_clearance = std::min(st.min_clearance, kHalf - std::abs(x[0]) - kRadius);
    if (k >= 600) lo = std::min(lo, x[0]), hi = std::max(hi, x[0]);
  }
  st.late_swing = hi - lo;
  return st;
}

// The paper's law (the position alone) is underdamped against the plant's lag: under +/-1 N
// the vehicle hits a wall, under +/-0.6 N it comes within 0.1 m. Applied 0.3 s ahead
// (lookahead_s) it keeps 0.14 m and 0.18 m. Without a force, the look-ahead alone still
// chatters where the nearest wall changes sides; with opposite_wall the vehicle settles in
// the middle.
TEST(ClosedLoop, GeofenceLookaheadHoldsAHoverInANarrowPassageOffBothWalls) {
  filters::Geofence::Params paper, ahead, both;
  ahead.lookahead_s = 0.3;
  both.lookahead_s = 0.3;
  both.opposite_wall = true;
  const PassageStats p10 = hover_in_passage(paper, 1.0), a10 = hover_in_passage(ahead, 1.0);
  const PassageStats p06 = hover_in_passage(paper, 0.6), a06 = hover_in_passage(ahead, 0.6);
  const PassageStats p0 = hover_in_passage(paper, 0.0), a0 = hover_in_passage(ahead, 0.0),
                     b0 = hover_in_passage(both, 0.0), b10 = hover_in_passage(both, 1.0);
  std::printf(
      "hover in a 1.4 m passage, min clearance / late swing (m): +/-1 N: paper %.3f / %.3f, "
      "lookahead %.3f / %.3f, with opposite wall %.3f / %.3f; +/-0.6 N: paper %.3f / %.3f, "
      "lookahead %.3f / %.3f; no force: paper %.3f / %.3f, lookahead %.3f / %.3f, with "
      "opposite wall %.3f / %.3f\n",
      p10.min_clearance, p10.late_swing, a10.min_clearance, a10.late_swing, b10.min_clearance,
      b10.late_swing, p06.min_clearance, p06.late_swing, a06.min_clearance, a06.late_swing,
      p0.min_clearance, p0.late_swing, a0.min_clearance, a0.late_swing, b0.min_clearance,
      b0.late_swing);
  EXPECT_LT(p10.min_clearance, 0.0);
  EXPECT_GT(a10.min_clearance, 0.1);
  EXPECT_GT(b10.min_clearance, 0.1);
  EXPECT_LT(p06.min_clearance, 0.12);
  EXPECT_GT(a06.min_clearance, 0.17);
  EXPECT_LT(a06.late_swing, 0.6 * p06.late_swing);
  EXPECT_GT(p0.late_swing, 0.2);  // the limit cycle
  EXPECT_GT(a0.late_swing, 0.03);
  EXPECT_LT(b0.late_swing, 0.02);
}

// The sound law with the reserve start and the cave's 0.05 m reserve, and that speed floor.
filters::BackupParams reserve_params(double min_speed) {
  filters::BackupParams p;
  p.mode = "sound";
  p.sound_lambda_start = "reserve";
  p.sound_tolerance_m = 0.05;
  p.sound_min_speed_mps = min_speed;
  return p;
}

// sound_min_speed_mps: a straight passage whose walls (x = -w and x = +w, points every 0.1 m)
// leave the hovering vehicle h_T = 0.054-0.059 m in the middle, 4-9 mm above the sound law's
// 0.05 m reserve: quadrotor16 with the cave's vehicle params, commanded at 3 m/s along it
// (+y) for 8 s, no force, prediction = plant. Returns the distance flown along the passage,
// the least h_T, the least clearance to the walls and the ticks at the floor.
struct AlongStats {
  double progress = 0;
  double min_h_T = INFINITY;
  double min_clearance = INFINITY;
  long floor_ticks = 0;
};
AlongStats along_passage(double min_speed) {
  constexpr double kW = 0.504;
  std::vector<double> pts;
  for (double sx : {-kW, kW})
    for (int i = 0; i <= 140; ++i)
      for (int j = 0; j <= 10; ++j) pts.insert(pts.end(), {sx, -2.0 + 0.1 * i, 1.0 + 0.1 * j});
  const Cloud cloud(std::move(pts));
  QuadOwned q{plugins::Quadrotor16Model(cave_quad_params())};
  StopHoverOwned bk;
  filters::BackupFilter f(reserve_params(min_speed), quad_predictor(q, bk), kUnc, 0.01);
  Plant plant(vehicle_ref(q), 0.001, 0.01);
  const double p0[3] = {0, 0, 1.5};
  q.model().hover_state(p0, 0.0, plant.x().data());
  const double v_in[4] = {0, 3, 0, 0};
  const double none[3] = {0, 0, 0};
  AlongStats st;
  for (int k = 0; k < 800; ++k) {
    auto& x = plant.x();
    cavern_filter_input in{k * 0.01, x.data(), static_cast<uint32_t>(x.size()), v_in, cloud.abi()};
    cavern_filter_output out = fresh_output();
    f.filter(in, out);
    st.min_h_T = std::min(st.min_h_T, out.h_T);
    plant.step(out.v_safe, none);
    st.min_clearance = std::min(st.min_clearance, kW - std::abs(x[0]) - kRadius);
  }
  st.progress = plant.x()[1];
  st.floor_ticks = f.min_speed_ticks();
  return st;
}

// Without the floor the reserve start lets 1-9 % of the command through, however far the
// passage goes on; with a 1 m/s floor the vehicle flies along it several times as far. The
// floor changes no acceptance test: h_T >= 0 at every tick and the walls kept beyond the
// hard margin, with and without it. Head on at a wall (fly(), from 3 m/s), where the floor's
// candidate costs the certificate, the floor stops the vehicle beyond the hard margin too.
TEST(ClosedLoop, SoundMinSpeedFliesOnAlongAPassageAtTheReserve) {
  const AlongStats off = along_passage(0.0), on = along_passage(1.0);
  std::printf(
      "passage at the reserve, 8 s at 3 m/s: no floor %.2f m (min h_T %.4f, clearance %.3f); "
      "1 m/s floor %.2f m (min h_T %.4f, clearance %.3f, %ld ticks at the floor)\n",
      off.progress, off.min_h_T, off.min_clearance, on.progress, on.min_h_T, on.min_clearance,
      on.floor_ticks);
  EXPECT_GT(on.progress, 3.0 * off.progress);
  EXPECT_GT(on.progress, 5.0);
  EXPECT_EQ(off.floor_ticks, 0);
  for (const AlongStats* s : {&off, &on}) {
    EXPECT_GE(s->min_h_T, 0.0);
    EXPECT_GT(s->min_clearance, 0.2);
  }
  for (double floor : {0.0, 1.0}) {
    const auto st = dash(reserve_params(floor), 0.0, 1e9, 0.0, 3.0);
    std::printf(
        "head on from 3 m/s, floor %.0f m/s: min clearance %.3f m, min h_T %.4f, "
        "final speed %.3f m/s\n",
        floor, st.min_clearance, st.min_h_T, st.final_speed);
    EXPECT_FALSE(st.collided);
    EXPECT_GT(st.min_clearance, 0.2);
    EXPECT_GE(st.min_h_T, 0.0);
    EXPECT_LT(st.final_speed, 0.1);
  }
}

TEST(Backup, SoundMinSpeedIsForTheSoundMode) {
  QuadOwned q;
  StopHoverOwned bk;
  filters::BackupParams p;
  p.sound_min_speed_mps = 1.0;
  EXPECT_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01), ParamError);
  p.mode = "sound";
  EXPECT_NO_THROW(filters::BackupFilter(p, quad_predictor(q, bk), kUnc, 0.01));
}

TEST(ClosedLoop, BaselinesAgainstTheWall) {
  {
    QuadOwned q;
    filters::CbfQp f(filters::CbfQp::Params{}, kRadius);
    const auto st = fly(f, q, 8.0);
    std::printf("cbf_qp: min clearance %.3f m, max speed %.2f\n", st.min_clearance, st.max_speed);
  }
  {
    QuadOwned q;
    StopHoverOwned bk;
    filters::Gatekeeper f(filters::Gatekeeper::Params{}, quad_predictor(q, bk), 0.01);
    const auto st = fly(f, q, 8.0);
    std::printf("gatekeeper: min clearance %.3f m, max speed %.2f, final speed %.2f\n",
                st.min_clearance, st.max_speed, st.final_speed);
    EXPECT_FALSE(st.collided);
  }
  {
    QuadOwned q;
    filters::Geofence f(filters::Geofence::Params{}, kRadius);
    const auto st = fly(f, q, 8.0);
    std::printf("geofence: min clearance %.3f m, max speed %.2f\n", st.min_clearance, st.max_speed);
  }
}

}  // namespace
}  // namespace cavern::test
