// Tests of the 16-state quadrotor model and its velocity controller (double precision).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "vehicles/quadrotor16/quadrotor16_model.hpp"
#include "vehicles/sim_util.hpp"

namespace cavern::plugins {
namespace {

using Model = Quadrotor16Model;
using State = std::array<double, Model::kStateDim>;
constexpr double kDeg = std::numbers::pi / 180.0;

State hover(const Model& m, double yaw = 0.0, std::array<double, 3> pos = {0, 0, 1.5}) {
  State x{};
  m.hover_state(pos.data(), yaw, x.data());
  return x;
}

// ---------------------------------------------------------------- equilibrium and free fall

struct HoverCase {
  double mass_kg;
  double yaw;
  std::array<double, 3> position;
};
void PrintTo(const HoverCase& c, std::ostream* os) {
  *os << "mass " << c.mass_kg << " yaw " << c.yaw;
}

class HoverTest : public ::testing::TestWithParam<HoverCase> {};

TEST_P(HoverTest, ZeroDerivativeWithHoverVoltages) {
  Model::Params p;
  p.mass_kg = GetParam().mass_kg;
  const Model m(p);
  const State x = hover(m, GetParam().yaw, GetParam().position);
  const double vh = m.hover_voltage(0.0, 0.0);
  const double u[4] = {vh, vh, vh, vh};
  State xd{};
  m.dynamics(x.data(), u, nullptr, xd.data());
  for (int i = 0; i < Model::kStateDim; ++i) {
    // Rotor speeds are ~455 rad/s, so their derivative gets a relative tolerance.
    const double tol = i >= Model::kOmega1 ? 1e-9 * x[i] : 1e-12;
    EXPECT_NEAR(xd[i], 0.0, tol) << "state " << m.info().state_names[i];
  }
}

INSTANTIATE_TEST_SUITE_P(Quadrotor16, HoverTest,
                         ::testing::Values(HoverCase{1.2, 0.0, {0, 0, 1.5}},
                                           HoverCase{1.2, 2.0, {3, -4, 10}},
                                           HoverCase{1.0, -3.0, {0, 0, 0}},
                                           HoverCase{1.5, 0.7, {-1, 2, 3}}));

class FreeFallTest : public ::testing::TestWithParam<std::array<double, 3>> {};

TEST_P(FreeFallTest, MotorsStoppedGivesMinusG) {
  const Model m;
  State x{};
  x[Model::kRoll] = GetParam()[0];
  x[Model::kPitch] = GetParam()[1];
  x[Model::kYaw] = GetParam()[2];
  x[Model::kVx] = 1.0;  // a velocity must not change the acceleration
  const double u[4] = {0, 0, 0, 0};
  State xd{};
  m.dynamics(x.data(), u, nullptr, xd.data());
  EXPECT_DOUBLE_EQ(xd[0], 1.0);
  EXPECT_EQ(xd[Model::kVx], 0.0);
  EXPECT_EQ(xd[Model::kVx + 1], 0.0);
  EXPECT_DOUBLE_EQ(xd[Model::kVx + 2], -m.params().gravity_mps2);
  for (int i = Model::kRoll; i < Model::kStateDim; ++i) EXPECT_EQ(xd[i], 0.0) << i;
}

INSTANTIATE_TEST_SUITE_P(Quadrotor16, FreeFallTest,
                         ::testing::Values(std::array<double, 3>{0, 0, 0},
                                           std::array<double, 3>{0.5, -0.3, 2.0},
                                           std::array<double, 3>{3.0, 1.2, -1.0}));

// ---------------------------------------------------------------- tilted hover

// Rotors at the level hover speed, so Fz = M g and a = g R(xi) e3 - g e3, with
// R e3 = (cy sp cr + sy sr, sy sp cr - cy sr, cp cr). The expected values were worked out by
// hand from that column (g = 9.80665):
struct TiltCase {
  double roll_deg, pitch_deg, yaw_deg;
  std::array<double, 3> accel;
};
void PrintTo(const TiltCase& c, std::ostream* os) {
  *os << "rpy_deg " << c.roll_deg << " " << c.pitch_deg << " " << c.yaw_deg;
}

class TiltedHoverTest : public ::testing::TestWithParam<TiltCase> {};

TEST_P(TiltedHoverTest, AccelerationMatchesHandDerivation) {
  const Model m;
  const auto& c = GetParam();
  State x = hover(m, c.yaw_deg * kDeg);
  x[Model::kRoll] = c.roll_deg * kDeg;
  x[Model::kPitch] = c.pitch_deg * kDeg;
  const double vh = m.hover_voltage(0.0, 0.0);
  const double u[4] = {vh, vh, vh, vh};
  State xd{};
  m.dynamics(x.data(), u, nullptr, xd.data());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(xd[Model::kVx + i], c.accel[i], 1e-9) << "axis " << i;
  // Equal rotor speeds and zero rates: no angular acceleration, no attitude change.
  for (int i = Model::kRoll; i < Model::kOmega1; ++i) EXPECT_NEAR(xd[i], 0.0, 1e-12) << i;
}

INSTANTIATE_TEST_SUITE_P(
    Quadrotor16, TiltedHoverTest,
    ::testing::Values(
        // roll 10: (0, -g sin10, g (cos10 - 1))
        TiltCase{10, 0, 0, {0.0, -1.702906901517, -0.148985048923}},
        // pitch 10: (g sin10, 0, g (cos10 - 1))
        TiltCase{0, 10, 0, {1.702906901517, 0.0, -0.148985048923}},
        // pitch 10 facing north: the forward tilt points to +y
        TiltCase{0, 10, 90, {0.0, 1.702906901517, -0.148985048923}},
        // roll 20, yaw 45: (g sin45 sin20, -g sin45 sin20, g (cos20 - 1))
        TiltCase{20, 0, 45, {2.371686941622, -2.371686941622, -0.591413360370}},
        // roll 10, pitch 10: (g sin10 cos10, -g sin10, -g sin^2 10)
        TiltCase{10, 10, 0, {1.677035919272, -1.702906901517, -0.295706680185}}));

// u_hover(phi, theta): at the tilted hover speed and voltage, the rotors are in steady state
// and the vertical acceleration vanishes.
TEST(Quadrotor16, HoverVoltageBalancesGravityWhenTilted) {
  const Model m;
  for (double tilt_deg : {0.0, 10.0, 25.0, 40.0}) {
    State x = hover(m);
    x[Model::kRoll] = tilt_deg * kDeg;
    x[Model::kPitch] = -0.5 * tilt_deg * kDeg;
    const double w = m.hover_speed(x[Model::kRoll], x[Model::kPitch]);
    for (int i = 0; i < 4; ++i) x[Model::kOmega1 + i] = w;
    const double vh = m.hover_voltage(x[Model::kRoll], x[Model::kPitch]);
    const double u[4] = {vh, vh, vh, vh};
    State xd{};
    m.dynamics(x.data(), u, nullptr, xd.data());
    EXPECT_NEAR(xd[Model::kVx + 2], 0.0, 1e-12) << tilt_deg;
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(xd[Model::kOmega1 + i], 0.0, 1e-9 * w) << tilt_deg;
  }
}

// ---------------------------------------------------------------- rotation and mixer

TEST(Quadrotor16, RotationIsOrthonormal) {
  std::mt19937_64 rng(20260101);
  std::uniform_real_distribution<double> ang(-std::numbers::pi, std::numbers::pi);
  for (int n = 0; n < 1000; ++n) {
    const double r = ang(rng), p = 0.5 * ang(rng), y = ang(rng);
    const auto R = Model::rotation(r, p, y);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double dot = 0;
        for (int k = 0; k < 3; ++k) dot += R[3 * k + i] * R[3 * k + j];
        EXPECT_NEAR(dot, i == j ? 1.0 : 0.0, 1e-14);
      }
    const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                       R[2] * (R[3] * R[7] - R[4] * R[6]);
    EXPECT_NEAR(det, 1.0, 1e-14);
    // The third column is the thrust direction that f uses.
    State x{};
    x[Model::kRoll] = r;
    x[Model::kPitch] = p;
    x[Model::kYaw] = y;
    const Model m;
    const double w = 400.0;
    for (int i = 0; i < 4; ++i) x[Model::kOmega1 + i] = w;
    const double u[4] = {0, 0, 0, 0};
    State xd{};
    m.dynamics(x.data(), u, nullptr, xd.data());
    const double a = 4 * m.params().kf * w * w / m.params().mass_kg;
    EXPECT_NEAR(xd[Model::kVx + 0], a * R[2], 1e-12);
    EXPECT_NEAR(xd[Model::kVx + 1], a * R[5], 1e-12);
    EXPECT_NEAR(xd[Model::kVx + 2] + m.params().gravity_mps2, a * R[8], 1e-12);
  }
}

// The mixer's sign pattern for an axis, applied to the squared rotor speeds, must produce a
// positive torque about that axis and none about the others (15b vs 17).
class MixerTest : public ::testing::TestWithParam<int> {};

TEST_P(MixerTest, PositiveCommandGivesPositiveTorque) {
  const int axis = GetParam();
  const std::array<double, 4>& sign =
      axis == 0 ? Model::kRollSign : (axis == 1 ? Model::kPitchSign : Model::kYawSign);
  const Model m;
  State x = hover(m);
  const double w = x[Model::kOmega1];
  for (int i = 0; i < 4; ++i) x[Model::kOmega1 + i] = std::sqrt(w * w + 1000.0 * sign[i]);
  const double u[4] = {0, 0, 0, 0};
  State xd{};
  m.dynamics(x.data(), u, nullptr, xd.data());
  for (int j = 0; j < 3; ++j) {
    if (j == axis)
      EXPECT_GT(xd[Model::kWx + j], 1e-3);
    else
      EXPECT_NEAR(xd[Model::kWx + j], 0.0, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Quadrotor16, MixerTest, ::testing::Values(0, 1, 2), [](const auto& pinfo) {
  return std::string(pinfo.param == 0 ? "roll" : pinfo.param == 1 ? "pitch" : "yaw");
});

// Closed-loop signs: a perturbation or command must make the named state move the named way.
struct SignCase {
  const char* name;
  int perturbed;  // state index perturbed before the run, or -1
  double perturbation;
  std::array<double, 4> v_des;
  int watched;  // state index checked after the run
  double expected_sign;
};
void PrintTo(const SignCase& c, std::ostream* os) { *os << c.name; }

class ControllerSignTest : public ::testing::TestWithParam<SignCase> {};

TEST_P(ControllerSignTest, MovesTheRightWay) {
  const auto& c = GetParam();
  const Model m;
  State x = hover(m);
  if (c.perturbed >= 0) x[c.perturbed] = c.perturbation;
  test::simulate<Model, Model::kStateDim, Model::kInputDim>(
      m, x, 0.05, 0.001, 0.001, [&](double) { return c.v_des; }, [](double, const State&) {});
  EXPECT_GT(c.expected_sign * x[c.watched], 1e-4) << c.name << ": " << x[c.watched];
}

INSTANTIATE_TEST_SUITE_P(
    Quadrotor16, ControllerSignTest,
    ::testing::Values(
        SignCase{"roll_restores", Model::kRoll, -0.1, {0, 0, 0, 0}, Model::kWx, +1},
        SignCase{"pitch_restores", Model::kPitch, 0.1, {0, 0, 0, 0}, Model::kWx + 1, -1},
        SignCase{"vy_command_rolls_left", -1, 0, {0, 1, 0, 0}, Model::kRoll, -1},
        SignCase{"vx_command_pitches_forward", -1, 0, {1, 0, 0, 0}, Model::kPitch, +1},
        SignCase{"vz_command_climbs", -1, 0, {0, 0, 1, 0}, Model::kVx + 2, +1},
        SignCase{"yaw_rate_command_turns_left", -1, 0, {0, 0, 0, 1}, Model::kWx + 2, +1}),
    [](const auto& pinfo) { return std::string(pinfo.param.name); });

TEST(Quadrotor16, NormalizeWrapsYaw) {
  const Model m;
  const double pi = std::numbers::pi;
  for (auto [in, out] : std::array<std::pair<double, double>, 6>{{{0.5, 0.5},
                                                                  {pi, pi},
                                                                  {-pi, pi},
                                                                  {3 * pi / 2, -pi / 2},
                                                                  {-5 * pi / 2, -pi / 2},
                                                                  {21 * pi + 0.25, -pi + 0.25}}}) {
    State x{};
    x[Model::kYaw] = in;
    m.normalize(x.data());
    EXPECT_NEAR(x[Model::kYaw], out, 1e-12) << in;
    EXPECT_GT(x[Model::kYaw], -pi);
    EXPECT_LE(x[Model::kYaw], pi);
  }
}

// ---------------------------------------------------------------- RK4 order

class Rk4OrderTest : public ::testing::TestWithParam<std::array<double, 4>> {};

// Open loop with constant, slightly unbalanced voltages and a disturbance for 1 s: a smooth
// trajectory that rolls, pitches (up to 70 deg), yaws and climbs. The error against a
// 0.125 ms reference must fall 16-fold when dt halves (8 -> 4 -> 2 ms; at 1 ms the mildest
// case is already near round-off).
TEST_P(Rk4OrderTest, ErrorRatioIsSixteen) {
  const Model m;
  const double vh = m.hover_voltage(0, 0);
  double u[4];
  for (int i = 0; i < 4; ++i) u[i] = vh + GetParam()[i];
  const double d[3] = {0.3, -0.2, 0.1};
  auto run = [&](double dt) {
    State x = hover(m, 0.4);
    x[Model::kVx] = 1.0;
    const long n = std::lround(1.0 / dt);
    for (long k = 0; k < n; ++k) test::rk4_step(m, x, u, d, dt);
    return x;
  };
  const State ref = run(1.0 / 8000);
  auto err = [&](const State& x) {
    double e = 0;
    for (int i = 0; i < Model::kStateDim; ++i)
      e = std::max(e, std::fabs(x[i] - ref[i]) / (1.0 + std::fabs(ref[i])));
    return e;
  };
  const double e1 = err(run(1.0 / 125)), e2 = err(run(1.0 / 250)), e3 = err(run(1.0 / 500));
  RecordProperty("ratio_8ms_4ms", std::to_string(e1 / e2));
  RecordProperty("ratio_4ms_2ms", std::to_string(e2 / e3));
  EXPECT_GT(e1 / e2, 14.0) << e1 << " " << e2;
  EXPECT_LT(e1 / e2, 18.0) << e1 << " " << e2;
  EXPECT_GT(e2 / e3, 14.0) << e2 << " " << e3;
  EXPECT_LT(e2 / e3, 18.0) << e2 << " " << e3;
}

INSTANTIATE_TEST_SUITE_P(Quadrotor16, Rk4OrderTest,
                         ::testing::Values(std::array<double, 4>{0.05, -0.03, 0.04, -0.02},
                                           std::array<double, 4>{0.4, 0.3, 0.35, 0.38},
                                           std::array<double, 4>{-0.06, 0.04, 0.05, -0.03}));

// ---------------------------------------------------------------- velocity tracking

struct StepCase {
  int channel;  // 0..2 velocity axis, 3 yaw rate
  double step;
  double initial_yaw;
  double control_dt;
};
void PrintTo(const StepCase& c, std::ostream* os) {
  *os << "channel " << c.channel << " step " << c.step << " yaw " << c.initial_yaw << " ctrl_dt "
      << c.control_dt;
}

std::string step_name(const ::testing::TestParamInfo<StepCase>& info) {
  static const char* kNames[] = {"vx", "vy", "vz", "yaw_rate"};
  const auto& c = info.param;
  std::string s = std::string(kNames[c.channel]) + (c.step > 0 ? "_up" : "_down") + "_yaw" +
                  std::to_string(static_cast<int>(std::lround(c.initial_yaw * 10))) + "_ctrl" +
                  std::to_string(static_cast<int>(std::lround(c.control_dt * 1000))) + "ms";
  for (auto& ch : s)
    if (ch == '-') ch = 'm';
  return s;
}

class StepTest : public ::testing::TestWithParam<StepCase> {};

// From hover, a step in one channel of v_des: the tracked quantity settles (stays within 5%
// of the step) inside the documented time, the other velocity channels stay small, and the
// whole 20 s run stays bounded and ends at rest in attitude.
TEST_P(StepTest, TracksWithinDocumentedSettlingTime) {
  const auto& c = GetParam();
  const Model m;
  State x = hover(m, c.initial_yaw);
  std::array<double, 4> v{0, 0, 0, 0};
  v[c.channel] = c.step;
  const int watched = c.channel < 3 ? Model::kVx + c.channel : Model::kWx + 2;
  double settled_after = 0.0, max_cross = 0.0, max_abs = 0.0;
  test::simulate<Model, Model::kStateDim, Model::kInputDim>(
      m, x, 20.0, 0.001, c.control_dt, [&](double) { return v; },
      [&](double t, const State& s) {
        if (std::fabs(s[watched] - c.step) > 0.05 * std::fabs(c.step)) settled_after = t;
        for (int j = 0; j < 3; ++j)
          if (j != c.channel) max_cross = std::max(max_cross, std::fabs(s[Model::kVx + j]));
        for (int i = Model::kVx; i < Model::kOmega1; ++i)
          if (i != Model::kYaw) max_abs = std::max(max_abs, std::fabs(s[i]));
        ASSERT_TRUE(std::isfinite(s[watched]));
      });
  const double limit = c.channel < 2    ? Model::kSettlingHorizontalS
                       : c.channel == 2 ? Model::kSettlingVerticalS
                                        : Model::kSettlingYawRateS;
  RecordProperty("settling_time_s", std::to_string(settled_after));
  EXPECT_LT(settled_after, limit);
  EXPECT_NEAR(x[watched], c.step, 1e-3 * std::fabs(c.step));
  EXPECT_LT(max_cross, 0.1);
  EXPECT_LT(max_abs, 5.0);  // velocities, angles and rates stay bounded
  EXPECT_NEAR(x[Model::kRoll], 0.0, 1e-3);
  EXPECT_NEAR(x[Model::kPitch], 0.0, 1e-3);
}

std::vector<StepCase> step_cases() {
  std::vector<StepCase> cases;
  for (int channel : {0, 1, 2, 3})
    for (double sign : {+1.0, -1.0})
      for (double yaw : {0.0, 0.7})
        for (double control_dt : {0.001, 0.01})
          // Velocity steps are 2 m/s; the yaw-rate step is 1 rad/s (57 deg/s).
          cases.push_back({channel, sign * (channel == 3 ? 1.0 : 2.0), yaw, control_dt});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Quadrotor16, StepTest, ::testing::ValuesIn(step_cases()), step_name);

// Random 5 m/s-class commands every 2 s for 20 s at the default 100 Hz control rate: the
// closed loop never diverges and tracks each command by the end of its 2 s window.
TEST(Quadrotor16, RandomCommandsStayStable) {
  const Model m;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::array<std::array<double, 4>, 10> cmds;
  for (auto& c : cmds) c = {5 * uni(rng), 5 * uni(rng), 2 * uni(rng), uni(rng)};
  State x = hover(m, 0.3);
  double worst_tilt = 0, worst_end_error = 0;
  test::simulate<Model, Model::kStateDim, Model::kInputDim>(
      m, x, 20.0, 0.001, 0.01,
      [&](double t) { return cmds[std::min<size_t>(9, static_cast<size_t>(t / 2.0))]; },
      [&](double t, const State& s) {
        worst_tilt =
            std::max({worst_tilt, std::fabs(s[Model::kRoll]), std::fabs(s[Model::kPitch])});
        const double phase = std::fmod(t, 2.0);
        if (phase > 1.999 || phase < 1e-9) {
          const auto& c = cmds[std::min<size_t>(9, static_cast<size_t>((t - 1e-6) / 2.0))];
          for (int j = 0; j < 3; ++j)
            worst_end_error = std::max(worst_end_error, std::fabs(s[Model::kVx + j] - c[j]));
        }
      });
  EXPECT_LT(worst_tilt, 40 * kDeg);
  EXPECT_LT(worst_end_error, 0.1);
}

// ---------------------------------------------------------------- integral action

// Hover under 1 N force steps (1 s on, 1 s off, 10 s) along one world axis, v_des = 0; returns
// the largest displacement along that axis and the state dimension seen.
struct PushResult {
  double max_displacement_m = 0;
  double max_speed_mps = 0;
};
PushResult push(const Model& m, int axis) {
  std::array<double, Model::kMaxStateDim> x{};
  const double pos[3] = {0, 0, 1.5};
  m.hover_state(pos, 0.7, x.data());
  std::array<double, Model::kMaxInputDim> u{};
  PushResult r;
  const double v0[4] = {0, 0, 0, 0};
  for (long k = 0; k < 10000; ++k) {
    double d[3] = {0, 0, 0};
    d[axis] = std::fmod(k * 0.001, 2.0) < 1.0 ? 1.0 : 0.0;
    if (k % 10 == 0) m.controller(x.data(), v0, u.data());
    test::rk4_step(m, x, u.data(), d, 0.001);
    r.max_displacement_m = std::max(r.max_displacement_m, std::fabs(x[axis] - pos[axis]));
    r.max_speed_mps = std::max(r.max_speed_mps, std::fabs(x[Model::kVx + axis]));
  }
  return r;
}

TEST(Quadrotor16, IntegralActionHoldsAgainstForceSteps) {
  Model::Params pi;
  pi.gain_v_i = 0.3;  // the disturbed scenarios' gains
  pi.gain_vz_i = 1.5;
  const Model pd, pid(pi);
  EXPECT_EQ(pd.info().state_dim, 16u);
  EXPECT_EQ(pid.info().state_dim, 19u);
  EXPECT_EQ(pid.info().input_dim, 7u);
  EXPECT_STREQ(pid.info().state_names[Model::kInt], "ix");
  for (int axis = 0; axis < 3; ++axis) {
    const PushResult without = push(pd, axis), with = push(pid, axis);
    // The PD loop drifts without bound (a steady velocity error per push); the PI loop holds.
    EXPECT_GT(without.max_displacement_m, 1.0) << axis;
    EXPECT_LT(with.max_displacement_m, 0.4) << axis;
    EXPECT_LT(with.max_displacement_m, 0.4 * without.max_displacement_m) << axis;
  }
}

// Hover stays an equilibrium; a 2 m/s step: with small gains the integral band keeps the P
// term in charge (settles like the PD loop); with the disturbed scenarios' gains the step
// costs about twice the settling time (the price of holding against 1 N; documented in the
// model header).
TEST(Quadrotor16, IntegralActionKeepsHoverAndStepResponse) {
  struct Case {
    double ki, kzi, settle_s, overshoot_mps;
  };
  for (const Case c : {Case{0.15, 1.0, Model::kSettlingHorizontalS, 0.1}, Case{0.3, 1.5, 2.0, 0.15}}) {
    Model::Params pi;
    pi.gain_v_i = c.ki;
    pi.gain_vz_i = c.kzi;
    const Model m(pi);
    std::array<double, Model::kMaxStateDim> x{}, xd{};
    const double pos[3] = {1, 2, 3};
    m.hover_state(pos, 0.3, x.data());
    std::array<double, Model::kMaxInputDim> u{};
    const double v0[4] = {0, 0, 0, 0};
    m.controller(x.data(), v0, u.data());
    m.dynamics(x.data(), u.data(), nullptr, xd.data());
    for (int i = 0; i < Model::kMaxStateDim; ++i)
      EXPECT_NEAR(xd[i], 0.0, i >= Model::kOmega1 && i < Model::kInt ? 1e-9 * x[i] : 1e-12) << i;
    double settled = 0, overshoot = 0;
    const double v2[4] = {2, 0, 0, 0};
    for (long k = 0; k < 5000; ++k) {
      if (k % 10 == 0) m.controller(x.data(), v2, u.data());
      test::rk4_step(m, x, u.data(), nullptr, 0.001);
      if (std::fabs(x[Model::kVx] - 2.0) > 0.1) settled = (k + 1) * 0.001;
      overshoot = std::max(overshoot, x[Model::kVx] - 2.0);
    }
    EXPECT_LT(settled, c.settle_s) << c.ki;
    EXPECT_LT(overshoot, c.overshoot_mps) << c.ki;
  }
}

// Stop after an approach: 3 s at 3 m/s along -y against a 1 N force along +y (the integral
// winds up towards the motion to hold against it), then v_des = 0 for 3 s with the force
// turned towards -y, the direction of travel (the bounded random force can turn like this
// within its 0.5 s correlation time).
// Returns how far the vehicle went after the stop command and how long it kept moving along
// -y. The band freezes the wound integral while the braking error is large, so without
// unwinding it keeps tilting towards -y (session 13's cave contacts).
struct StopResult {
  double overshoot_m = 0;  // displacement along -y after the stop command
  double closing_s = 0;    // time after the stop command with vy < -0.05 m/s
  double wound_iy = 0;     // the y integral when the stop is commanded
};
StopResult stop_after_approach(bool unwind) {
  Model::Params pi;
  pi.gain_v_i = 0.3;
  pi.gain_vz_i = 1.5;
  pi.integral_unwind = unwind;
  const Model m(pi);
  std::array<double, Model::kMaxStateDim> x{};
  const double pos[3] = {0, 0, 1.5};
  m.hover_state(pos, 0.0, x.data());
  std::array<double, Model::kMaxInputDim> u{};
  const double fly[4] = {0, -3, 0, 0}, stop[4] = {0, 0, 0, 0};
  const double against[3] = {0, 1.0, 0}, along[3] = {0, -1.0, 0};
  StopResult r;
  double y_stop = 0;
  for (long k = 0; k < 6000; ++k) {
    const bool stopping = k >= 3000;
    if (k == 3000) {
      y_stop = x[Model::kX + 1];
      r.wound_iy = x[Model::kInt + 1];
    }
    if (k % 10 == 0) m.controller(x.data(), stopping ? stop : fly, u.data());
    test::rk4_step(m, x, u.data(), stopping ? along : against, 0.001);
    if (stopping) {
      r.overshoot_m = std::max(r.overshoot_m, y_stop - x[Model::kX + 1]);
      if (x[Model::kVx + 1] < -0.05) r.closing_s = (k - 2999) * 0.001;
    }
  }
  return r;
}

TEST(Quadrotor16, IntegralUnwindStopsSoonerAfterAnApproach) {
  const StopResult frozen = stop_after_approach(false), unwound = stop_after_approach(true);
  // The approach winds the integral towards the motion in both cases.
  EXPECT_LT(frozen.wound_iy, -0.1);
  EXPECT_DOUBLE_EQ(frozen.wound_iy, unwound.wound_iy);
  // Unwinding shortens the stop and ends the creep towards -y.
  EXPECT_LT(unwound.overshoot_m, frozen.overshoot_m - 0.1);
  EXPECT_LT(unwound.closing_s, frozen.closing_s - 0.5);
  std::printf("stop after 3 m/s under 1 N (i_y %.3f m): overshoot %.3f / %.3f m, closing %.2f / "
              "%.2f s (frozen / unwind)\n",
              frozen.wound_iy, frozen.overshoot_m, unwound.overshoot_m, frozen.closing_s,
              unwound.closing_s);
}

}  // namespace
}  // namespace cavern::plugins
