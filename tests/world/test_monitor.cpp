#include <gtest/gtest.h>

#include <random>

#include "world/geometry.hpp"
#include "world/monitor.hpp"
#include "world/synthetic.hpp"
#include "world/world.hpp"

using cavern::Monitor;
using cavern::World;
namespace syn = cavern::synthetic;

namespace {

// Brute force over every triangle: centre distance at a point, and swept contact of a step.
struct Brute {
  const World& w;
  double point(const Eigen::Vector3d& p) const {
    double d = 1e300;
    for (size_t k = 0; k < w.triangle_count(); ++k) {
      const auto t = w.triangle(k);
      d = std::min(d, cavern::geom::point_triangle_distance(p, t[0], t[1], t[2]));
    }
    return d;
  }
  double segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    double d = 1e300;
    for (size_t k = 0; k < w.triangle_count(); ++k) {
      const auto t = w.triangle(k);
      d = std::min(d, cavern::geom::segment_triangle_distance(a, b, t[0], t[1], t[2]));
    }
    return d;
  }
};

struct Truth {
  double min_clearance = 1e300;
  int episodes = 0;
  double first_t = std::numeric_limits<double>::quiet_NaN();
};

// Runs the monitor and the brute force over positions p[0..n-1] (dt apart).
Truth run(Monitor& m, const World& w, const std::vector<Eigen::Vector3d>& p, double dt,
          double vmax) {
  Brute b{w};
  Truth t;
  bool in = false;
  t.min_clearance = b.point(p[0]) - m.radius();
  for (size_t i = 1; i < p.size(); ++i) {
    m.step(i * dt, p[i - 1], p[i], vmax);
    t.min_clearance = std::min(t.min_clearance, b.point(p[i]) - m.radius());
    const bool c = b.segment(p[i - 1], p[i]) <= m.radius();
    EXPECT_EQ(m.in_contact(), c) << "step " << i;
    if (c && !in) {
      ++t.episodes;
      if (std::isnan(t.first_t)) t.first_t = i * dt;
    }
    in = c;
  }
  return t;
}

std::shared_ptr<const World> thin_wall() {
  // A wall 2 cm thick at x in [0, 0.02], 10 m x 10 m.
  const syn::Mesh m = syn::box({0, -5, -5}, {0.02, 5, 5}, 8);
  return World::from_triangles(m.vertices, m.indices, "thin_wall");
}

}  // namespace

TEST(Monitor, PassingThroughAThinWallBetweenStepsIsAContact) {
  auto w = thin_wall();
  Monitor m(w, 0.05);
  // 20 m/s, 10 ms steps: 0.2 m a step; the sphere is never touching at a step end point.
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 12; ++i) p.emplace_back(-1.09 + 0.2 * i, 0.3, 0.1);
  const Truth t = run(m, *w, p, 0.01, 20);
  EXPECT_GT(t.min_clearance, 0);  // no end point touches
  EXPECT_TRUE(m.collided());
  EXPECT_EQ(m.collisions(), 1);
  EXPECT_EQ(t.episodes, 1);
  EXPECT_DOUBLE_EQ(m.first_collision_t(), t.first_t);
  EXPECT_NEAR(m.min_clearance(), t.min_clearance, 1e-12);
}

TEST(Monitor, GrazingTheWall) {
  auto w = thin_wall();
  const double r = 0.25, dt = 0.001;
  for (double miss : {1e-4, -1e-4, 0.02}) {
    Monitor m(w, r);
    // Fly along y at 5 m/s while the x distance dips to r + miss and back.
    std::vector<Eigen::Vector3d> p;
    for (int i = 0; i <= 2000; ++i) {
      const double s = i * dt;
      const double x = -(r + miss) - 0.5 * (s - 1) * (s - 1);
      p.emplace_back(x, -4 + 5 * s, 0.7);
    }
    const Truth t = run(m, *w, p, dt, 6);
    EXPECT_NEAR(m.min_clearance(), t.min_clearance, 1e-12) << miss;
    EXPECT_NEAR(m.min_clearance(), miss, 1e-6) << miss;
    EXPECT_EQ(m.collisions(), t.episodes) << miss;
    EXPECT_EQ(m.collided(), miss < 0) << miss;
    if (miss < 0)
      EXPECT_DOUBLE_EQ(m.first_collision_t(), t.first_t);
    else
      EXPECT_TRUE(std::isnan(m.first_collision_t()));
    EXPECT_NEAR(m.last_clearance(), Brute{*w}.point(p.back()) - r, 1e-12);
    // Scheduled: far fewer full FCL queries than steps.
    EXPECT_LT(m.stats().fcl_distance, 200u) << miss;  // 2000 steps: < 1 in 10
  }
}

TEST(Monitor, RandomFlightsInATubeEqualBruteForce) {
  const syn::Mesh mesh = syn::noisy_tube(6000, 40, 1.2, 5);
  auto w = World::from_triangles(mesh.vertices, mesh.indices);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 4; ++trial) {
    Monitor m(w, 0.25);
    const double dt = 0.002, vmax = 6;
    std::vector<Eigen::Vector3d> p{syn::noisy_tube_centre(40, 0.1 * trial)};
    Eigen::Vector3d v(3, 0, 0);
    for (int i = 0; i < 1500; ++i) {
      v += Eigen::Vector3d(n(rng), n(rng), n(rng)) * 1.5;
      if (v.norm() > vmax) v *= vmax / v.norm();
      p.push_back(p.back() + v * dt);
    }
    const Truth t = run(m, *w, p, dt, vmax);
    EXPECT_NEAR(m.min_clearance(), t.min_clearance, 1e-12);
    EXPECT_EQ(m.collisions(), t.episodes);
    if (t.episodes) {
      EXPECT_DOUBLE_EQ(m.first_collision_t(), t.first_t);
    }
  }
}

TEST(Monitor, WallDashCollides) {
  auto w = thin_wall();
  Monitor m(w, 0.25);
  Eigen::Vector3d prev(-5, 0, 1.5);
  for (int i = 1; i <= 2000; ++i) {
    const Eigen::Vector3d p(-5 + 5 * i * 0.001, 0, 1.5);
    m.step(i * 0.001, prev, p, 5);
    prev = p;
  }
  EXPECT_TRUE(m.collided());
  EXPECT_NEAR(m.first_collision_t(), 0.95, 1e-3);  // sphere surface reaches x = 0 at t = 0.95
  EXPECT_LT(m.min_clearance(), 0);
  EXPECT_LT(m.stats().fcl_distance, 100u);
}
