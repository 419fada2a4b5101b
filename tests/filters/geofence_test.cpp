#include "filters/geofence/geofence.hpp"

#include <gtest/gtest.h>

#include "filter_test_util.hpp"

namespace cavern::test {
namespace {

using filters::Geofence;

// Wall at x = wx; vehicle at the origin (r = 0.25): clearance c = wx - 0.25.
cavern_filter_output run(const Geofence& g, double wx, const double* v_in) {
  Cloud wall = Cloud::wall_x(wx, 0, 0, 3.0, 0.05);
  double x[6] = {0, 0, 0, 0, 0, 0};
  cavern_filter_input in{0.0, x, 6, v_in, wall.abi()};
  cavern_filter_output out = fresh_output();
  g.filter(in, out);
  return out;
}

TEST(Geofence, FarAwayPassesUnchanged) {
  Geofence g(Geofence::Params{}, 0.25);
  const double v[4] = {3, 1, -0.5, 0.2};
  const auto out = run(g, 10.0, v);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(out.v_safe[i], v[i]);
  EXPECT_EQ(out.lambda, 1.0);
  EXPECT_NEAR(out.h_T, 10.0 - 0.25 - 0.2, 1e-12);
}

TEST(Geofence, RemovesProgressivelyMoreOfTheApproachComponent) {
  Geofence g(Geofence::Params{}, 0.25);
  const double v[4] = {3, 1, 0, 0.2};
  double prev = 3.0;
  for (double wx = 2.5; wx >= 0.75 + 1e-9; wx -= 0.05) {
    const auto out = run(g, wx, v);
    EXPECT_LE(out.v_safe[0], prev + 1e-12);
    EXPECT_NEAR(out.v_safe[1], 1.0, 1e-12);  // tangential part kept
    EXPECT_EQ(out.v_safe[3], 0.2);
    const double c = wx - 0.25;
    EXPECT_NEAR(out.v_safe[0], std::min(3.0, 2.0 * (c - 0.5)), 1e-9);
    prev = out.v_safe[0];
  }
  // At the soft margin: no approach at all.
  EXPECT_NEAR(run(g, 0.75, v).v_safe[0], 0.0, 1e-9);
}

TEST(Geofence, PushesOutInsideTheSoftMargin) {
  Geofence g(Geofence::Params{}, 0.25);
  const double zero[4] = {0, 0, 0, 0};
  double prev = 0;
  for (double c = 0.49; c > 0.0; c -= 0.05) {
    const auto out = run(g, c + 0.25, zero);
    EXPECT_LT(out.v_safe[0], 0.0);  // away from the wall
    EXPECT_LE(out.v_safe[0], prev + 1e-12);
    EXPECT_GE(out.v_safe[0], -0.5 - 1e-12);
    prev = out.v_safe[0];
  }
  EXPECT_NEAR(run(g, 0.2 + 0.25, zero).v_safe[0], -0.5, 1e-9);
  // Moving away faster than the push passes unchanged.
  const double away[4] = {-2, 0, 0, 0};
  EXPECT_DOUBLE_EQ(run(g, 0.6, away).v_safe[0], -2.0);
}

TEST(Geofence, ContinuousAcrossTheSoftMargin) {
  Geofence g(Geofence::Params{}, 0.25);
  const double v[4] = {1, 0, 0, 0};
  const double a = run(g, 0.75 + 1e-7, v).v_safe[0];
  const double b = run(g, 0.75 - 1e-7, v).v_safe[0];
  EXPECT_NEAR(a, b, 1e-5);
}

TEST(Geofence, EmptyCloudAndParams) {
  Geofence g(Geofence::Params{}, 0.25);
  Cloud empty;
  double x[6] = {0, 0, 0, 0, 0, 0};
  const double v[4] = {1, 2, 3, 4};
  cavern_filter_input in{0.0, x, 6, v, empty.abi()};
  cavern_filter_output out = fresh_output();
  g.filter(in, out);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(out.v_safe[i], v[i]);
  EXPECT_THROW(Geofence::param_table().parse_text(R"({"soft_margin_m":0.1})"), ParamError);
}

}  // namespace
}  // namespace cavern::test
