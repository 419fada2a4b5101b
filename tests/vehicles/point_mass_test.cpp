// Tests of the point-mass vehicle.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <ostream>

#include "vehicles/point_mass/point_mass_model.hpp"
#include "vehicles/sim_util.hpp"

namespace cavern::plugins {
namespace {

using Model = PointMassModel;
using State = std::array<double, Model::kStateDim>;

struct ResponseCase {
  double tau;
  std::array<double, 4> command;
};
void PrintTo(const ResponseCase& c, std::ostream* os) { *os << "tau " << c.tau; }

class PointMassResponseTest : public ::testing::TestWithParam<ResponseCase> {};

// Unsaturated, v(t) = v_cmd (1 - exp(-t / tau)) and p(t) = v_cmd (t - tau (1 - exp(-t / tau))).
TEST_P(PointMassResponseTest, FirstOrderVelocityResponse) {
  Model::Params p;
  p.time_constant_s = GetParam().tau;
  const Model m(p);
  State x{};
  const double pos[3] = {1, 2, 3};
  m.hover_state(pos, 0.0, x.data());
  const auto cmd = GetParam().command;
  const double t_end = 1.0;
  test::simulate<Model, Model::kStateDim, Model::kInputDim>(
      m, x, t_end, 0.001, 0.01, [&](double) { return cmd; }, [](double, const State&) {});
  const double e = std::exp(-t_end / p.time_constant_s);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(x[3 + i], cmd[i] * (1 - e), 1e-9) << i;
    EXPECT_NEAR(x[i], pos[i] + cmd[i] * (t_end - p.time_constant_s * (1 - e)), 1e-9) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(PointMass, PointMassResponseTest,
                         ::testing::Values(ResponseCase{0.3, {1, 0, 0, 0}},
                                           ResponseCase{0.3, {-2, 1.5, 0.5, 3}},
                                           ResponseCase{1.0, {5, -5, 2, 0}}));

struct AccelCase {
  double v, v_cmd, d, expected;
};
void PrintTo(const AccelCase& c, std::ostream* os) {
  *os << "v " << c.v << " v_cmd " << c.v_cmd << " d " << c.d;
}

class PointMassAccelTest : public ::testing::TestWithParam<AccelCase> {};

// Per-axis saturation at max_accel_mps2 (10), then the disturbance d / m (m = 1.2) on top.
TEST_P(PointMassAccelTest, SaturatesThenAddsDisturbance) {
  const Model m;
  const auto& c = GetParam();
  const State x{0, 0, 0, c.v, c.v, c.v};
  const double u[4] = {c.v_cmd, c.v_cmd, c.v_cmd, 0};
  const double d[3] = {c.d, c.d, c.d};
  State xd{};
  m.dynamics(x.data(), u, d, xd.data());
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(xd[i], c.v);
    EXPECT_NEAR(xd[3 + i], c.expected, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(PointMass, PointMassAccelTest,
                         ::testing::Values(AccelCase{0, 0, 0, 0},        // at rest
                                           AccelCase{0, 1.5, 0, 5},      // 1.5 / 0.3
                                           AccelCase{0, 10, 0, 10},      // saturated
                                           AccelCase{4, -10, 0, -10},    // saturated
                                           AccelCase{0, 0, 1.2, 1},      // d / m
                                           AccelCase{0, 10, -2.4, 8}));  // both

TEST(PointMass, ControllerPassesCommandAndKinematicsAreLevel) {
  const Model m;
  const State x{1, 2, 3, 4, 5, 6};
  const double v[4] = {1, -2, 0.5, 0.3};
  double u[4];
  m.controller(x.data(), v, u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(u[i], v[i]);
  const auto k = m.kinematics(x.data());
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(k.position[i], x[i]);
    EXPECT_EQ(k.velocity[i], x[3 + i]);
    EXPECT_EQ(k.rpy[i], 0.0);
    EXPECT_EQ(k.omega[i], 0.0);
  }
  const auto info = m.info();
  EXPECT_EQ(info.state_dim, 6u);
  EXPECT_EQ(info.input_dim, 4u);
  EXPECT_STREQ(info.state_names[3], "vx");
  EXPECT_EQ(info.collision_radius_m, 0.25);
}

}  // namespace
}  // namespace cavern::plugins
