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

// A passage: walls x = -w and x = +w (patches 6 m square, points every 5 cm); the vehicle
// at (x, 0, 0), r = 0.25.
Cloud passage(double w) { return Cloud::passage_x(w, 0, 0, 3.0, 0.05); }

cavern_filter_output run_at(const Geofence& g, const Cloud& cloud, double x0, const double* v_in) {
  double x[6] = {x0, 0, 0, 0, 0, 0};
  cavern_filter_input in{0.0, x, 6, v_in, cloud.abi()};
  cavern_filter_output out = fresh_output();
  g.filter(in, out);
  return out;
}

Geofence opposite_wall_geofence() {
  Geofence::Params p;
  p.opposite_wall = true;
  return Geofence(p, 0.25);
}

// Walls 1.24 m apart: 0.37 m of clearance on both sides in the middle, inside the 0.5 m soft
// margin. The paper's law pushes from the nearer wall, so its push changes sign at the middle
// (by twice 0.22 m/s); with opposite_wall the push is zero there and continuous across it,
// pointing to the middle from either side, and the command along the passage passes.
TEST(Geofence, OppositeWallCentresInsteadOfSwitchingSidesInANarrowPassage) {
  const Cloud cloud = passage(0.62);
  const Geofence paper(Geofence::Params{}, 0.25), two = opposite_wall_geofence();
  const double hover[4] = {0, 0, 0, 0};
  const double a = run_at(paper, cloud, -1e-6, hover).v_safe[0];
  const double b = run_at(paper, cloud, 1e-6, hover).v_safe[0];
  EXPECT_GT(a - b, 0.4);  // the switch: +0.22 left of the middle, -0.22 right of it
  EXPECT_NEAR(run_at(two, cloud, 0.0, hover).v_safe[0], 0.0, 1e-9);
  double prev = INFINITY;
  for (double x = -0.3; x <= 0.3 + 1e-9; x += 0.01) {
    const double v = run_at(two, cloud, x, hover).v_safe[0];
    EXPECT_LE(v, prev + 1e-12) << x;  // a spring: more push the farther out
    if (prev < INFINITY) {
      EXPECT_LT(prev - v, 0.03) << x;  // no jump
    }
    if (x < -0.005) {
      EXPECT_GT(v, 0.0) << x;  // towards the middle
    }
    if (x > 0.005) {
      EXPECT_LT(v, 0.0) << x;
    }
    EXPECT_GE(v, -0.5 - 1e-12);
    EXPECT_LE(v, 0.5 + 1e-12);
    prev = v;
  }
  const double along[4] = {2.0, 3.0, -0.5, 0.1};
  const auto out = run_at(two, cloud, 0.1, along);
  EXPECT_NEAR(out.v_safe[1], 3.0, 1e-9);
  EXPECT_NEAR(out.v_safe[2], -0.5, 1e-9);
  EXPECT_EQ(out.v_safe[3], 0.1);
  EXPECT_LT(out.v_safe[0], 0.0);  // the approach to the nearer wall at +0.62 is pushed back
  EXPECT_NEAR(out.h_T, 0.62 - 0.1 - 0.25 - 0.2, 1e-9);
}

// Where the far wall's bound does not bind, opposite_wall changes nothing: walls 2.4 m apart
// with the vehicle 0.45 m (clearance) from one of them (the far wall is found, 1.45 m away: it
// bounds the speed towards it at 1.9 m/s), walls 4 m apart (the mirror point's nearest is on
// the near wall: no point across) and one wall alone.
TEST(Geofence, OppositeWallIsThePapersLawWhereTheFarWallDoesNotBind) {
  const Geofence paper(Geofence::Params{}, 0.25), two = opposite_wall_geofence();
  const Cloud near = passage(1.2), wide = passage(2.0), one = Cloud::wall_x(2.0, 0, 0, 3.0, 0.05);
  const std::pair<const Cloud*, double> cases[] = {{&near, 0.5}, {&wide, 1.25}, {&one, 1.25}};
  for (const auto& [c, x0] : cases)
    for (const double vx : {-1.5, -1.0, 0.0, 0.5, 2.0, 4.0}) {
      const double v[4] = {vx, 0.7, 0.2, 0.0};
      const auto a = run_at(paper, *c, x0, v), b = run_at(two, *c, x0, v);
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(a.v_safe[i], b.v_safe[i], 1e-9) << vx;
      EXPECT_EQ(a.h_T, b.h_T);
    }
  // Faster than 1.9 m/s towards the far wall, its bound binds.
  const double v[4] = {-3.0, 0, 0, 0};
  EXPECT_NEAR(run_at(two, near, 0.5, v).v_safe[0], -1.9, 1e-9);
  EXPECT_EQ(run_at(paper, near, 0.5, v).v_safe[0], -3.0);
}

// lookahead_s: the law at p + tau v. Hovering, nothing changes; moving towards the wall it
// brakes sooner; moving away it pushes less. A step that would reach past the wall (10 m/s,
// 0.3 s, the wall 1.25 m away) is shortened to half the distance to it, so the law still sees
// the wall ahead and limits the approach instead of pushing through it.
TEST(Geofence, LookaheadAppliesTheLawAheadWithinTheFreeBall) {
  QuadOwned q;
  Geofence::Params lp;
  lp.lookahead_s = 0.3;
  const Geofence paper(Geofence::Params{}, 0.25), ahead(lp, 0.25, VehicleRef(vehicle_ref(q)));
  const Cloud wall = Cloud::wall_x(1.0, 0, 0, 3.0, 0.05);  // clearance 0.75 at the origin
  auto at = [&](const Geofence& g, double vx, const double* v_in) {
    std::vector<double> x(16);
    const double p0[3] = {0, 0, 0};
    q.model().hover_state(p0, 0.0, x.data());
    x[3] = vx;
    cavern_filter_input in{0.0, x.data(), 16, v_in, wall.abi()};
    cavern_filter_output out = fresh_output();
    g.filter(in, out);
    return out;
  };
  const double cmd[4] = {1.0, 0, 0, 0};
  EXPECT_NEAR(at(ahead, 0.0, cmd).v_safe[0], at(paper, 0.0, cmd).v_safe[0], 1e-12);
  // 1 m/s towards it: seen from 0.3 m ahead, 0.45 m of clearance: inside the soft margin.
  EXPECT_NEAR(at(ahead, 1.0, cmd).v_safe[0], -0.5 * (0.5 - 0.45) / 0.3, 1e-9);
  EXPECT_NEAR(at(paper, 1.0, cmd).v_safe[0], 2.0 * (0.75 - 0.5), 1e-9);
  // 1 m/s away: 1.05 m of clearance ahead allows 1 m/s of approach.
  EXPECT_NEAR(at(ahead, -1.0, cmd).v_safe[0], 1.0, 1e-9);
  // 10 m/s towards it: the step is 0.5 m (half of 1.0), 0.25 m of clearance ahead.
  const auto fast = at(ahead, 10.0, cmd);
  EXPECT_NEAR(fast.v_safe[0], -0.5 * (0.5 - 0.25) / 0.3, 1e-9);
  EXPECT_NEAR(fast.h_T, 0.75 - 0.2, 1e-9);  // h_T at p, not ahead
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
