#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <random>

#include "world/lidar.hpp"
#include "world/obstacles.hpp"

using cavern::Obstacles;

namespace {
std::vector<double> random_cloud(size_t n, uint64_t seed, double spread = 10) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-spread, spread);
  std::vector<double> p(3 * n);
  for (auto& x : p) x = u(rng);
  return p;
}
Eigen::Vector3d at(const std::vector<double>& p, size_t i) {
  return {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
}
double box_point(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& q) {
  return (q.cwiseMax(lo).cwiseMin(hi) - q).norm();
}
}  // namespace

TEST(Obstacles, EmptyCloud) {
  Obstacles o;
  size_t idx = 7;
  EXPECT_TRUE(std::isinf(o.nearest({0, 0, 0}, &idx)));
  EXPECT_TRUE(std::isinf(o.box_distance({0, 0, 0}, {1, 1, 1})));
  size_t out[4];
  EXPECT_EQ(o.within({0, 0, 0}, 5, out, 4), 0u);
  EXPECT_EQ(o.k_nearest({0, 0, 0}, 3, out), 0u);
  const auto& abi = o.abi();
  const double p[3] = {0, 0, 0};
  EXPECT_EQ(abi.count, 0u);
  EXPECT_TRUE(std::isinf(abi.nearest(abi.ctx, p, nullptr)));
}

namespace {
// 300 random queries of every kind against a brute force over pts (= o.points()).
void expect_brute_force(const Obstacles& o, const std::vector<double>& pts, uint64_t seed) {
  const size_t n = pts.size() / 3;
  ASSERT_EQ(o.size(), n);
  std::mt19937_64 rng(seed + 100);
  std::uniform_real_distribution<double> u(-14, 14), s(0, 4);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    // nearest
    double best = 1e300;
    size_t bi = 0;
    for (size_t i = 0; i < n; ++i) {
      const double d = (at(pts, i) - p).norm();
      if (d < best) best = d, bi = i;
    }
    size_t idx = 0;
    EXPECT_NEAR(o.nearest(p, &idx), best, 1e-12);
    EXPECT_EQ(idx, bi);
    // box distance, boxes of assorted shapes, some containing points
    const Eigen::Vector3d half(s(rng), s(rng), 0.1 * s(rng));
    const Eigen::Vector3d lo = p - half, hi = p + half;
    double bb = 1e300;
    for (size_t i = 0; i < n; ++i) bb = std::min(bb, box_point(lo, hi, at(pts, i)));
    EXPECT_NEAR(o.box_distance(lo, hi), bb, 1e-12);
    const double lo_a[3] = {lo.x(), lo.y(), lo.z()}, hi_a[3] = {hi.x(), hi.y(), hi.z()};
    EXPECT_NEAR(o.abi().box_distance(o.abi().ctx, lo_a, hi_a), bb, 1e-12);
    // radius, nearest first
    const double r = s(rng);
    std::vector<std::pair<double, size_t>> in;
    for (size_t i = 0; i < n; ++i) {
      const double d = (at(pts, i) - p).norm();
      if (d <= r) in.emplace_back(d, i);
    }
    std::sort(in.begin(), in.end());
    std::vector<size_t> out(8);
    const size_t total = o.within(p, r, out.data(), out.size());
    EXPECT_EQ(total, in.size());
    for (size_t i = 0; i < std::min(total, out.size()); ++i)
      EXPECT_NEAR((at(pts, out[i]) - p).norm(), in[i].first, 1e-12);
    // k nearest
    std::vector<double> all(n);
    for (size_t i = 0; i < n; ++i) all[i] = (at(pts, i) - p).norm();
    std::sort(all.begin(), all.end());
    size_t kn[6];
    const size_t got = o.k_nearest(p, 6, kn);
    EXPECT_EQ(got, std::min<size_t>(6, n));
    for (size_t i = 0; i < got; ++i) EXPECT_NEAR((at(pts, kn[i]) - p).norm(), all[i], 1e-12);
  }
}
}  // namespace

TEST(Obstacles, QueriesEqualBruteForce) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const size_t n = seed == 1 ? 5 : 3000;
    const auto pts = random_cloud(n, seed);
    Obstacles o;
    o.set_points(pts);
    expect_brute_force(o, pts, seed);
  }
}

// Several scans: the queries still equal a brute force over all kept points, and indices
// refer to the concatenation oldest first. Scans overlap, are apart, or are empty. With 4 and
// 10 scans kept the cloud is split over a big tree (whose oldest scans leave the window) and a
// small one; every phase of that cycle is reached.
TEST(Obstacles, MultiScanQueriesEqualBruteForce) {
  for (int keep : {1, 4, 10}) {
    Obstacles o;
    std::deque<std::vector<double>> kept;
    const uint64_t scans = keep == 10 ? 24 : 7;
    for (uint64_t k = 0; k < scans; ++k) {
      cavern::Scan s;
      if (k != 3 && k != 13) {
        s.points_world = random_cloud(k == 5 ? 1 : 300 + 40 * (k % 5), 50 + k, k % 2 ? 4 : 9);
        for (size_t i = 0; i < s.points_world.size(); i += 3) s.points_world[i] += 1.5 * k;
      }
      o.update(s, keep);
      kept.push_back(s.points_world);
      if (kept.size() > size_t(keep)) kept.pop_front();
      std::vector<double> all;
      for (const auto& v : kept) all.insert(all.end(), v.begin(), v.end());
      ASSERT_EQ(o.points(), all);
      SCOPED_TRACE(testing::Message() << "keep " << keep << " scan " << k);
      if (all.empty())
        EXPECT_TRUE(std::isinf(o.nearest({0, 0, 0})));
      else
        expect_brute_force(o, all, 200 + k);
    }
  }
}

// The rebuild work: with 10 scans kept each point goes into a tree build about
// 10/G + (G-1)/2 = 4 times (G = 4), not 10 times as with one tree rebuilt over the window.
TEST(Obstacles, RebuildWorkIsAFractionOfTheWindow) {
  EXPECT_EQ(Obstacles::group_for(1), 1);
  EXPECT_EQ(Obstacles::group_for(2), 1);
  EXPECT_EQ(Obstacles::group_for(10), 4);
  Obstacles o;
  const size_t per_scan = 100, scans = 400;
  for (uint64_t k = 0; k < scans; ++k) {
    cavern::Scan s;
    s.points_world = random_cloud(per_scan, k);
    o.update(s, 10);
  }
  const double per_point = double(o.points_indexed()) / double(per_scan * scans);
  EXPECT_GT(per_point, 3.5);
  EXPECT_LT(per_point, 4.5);
  Obstacles whole;
  for (uint64_t k = 0; k < 20; ++k) {
    cavern::Scan s;
    s.points_world = random_cloud(per_scan, k);
    whole.update(s, 1);
  }
  EXPECT_EQ(whole.points_indexed(), 20 * per_scan);
  // windowed = false: the whole window is rebuilt at every scan.
  Obstacles single;
  size_t expected = 0;
  for (uint64_t k = 0; k < 30; ++k) {
    cavern::Scan s;
    s.points_world = random_cloud(per_scan, k);
    single.update(s, 10, false);
    expected += single.size();
    expect_brute_force(single, single.points(), 900 + k);
  }
  EXPECT_EQ(single.points_indexed(), expected);
}

TEST(Obstacles, BoxDistanceOfFlatAndPointBoxes) {
  const auto pts = random_cloud(2000, 9);
  Obstacles o;
  o.set_points(pts);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-12, 12);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    Eigen::Vector3d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
    if (q % 3 == 0) hi = lo;          // a point
    if (q % 3 == 1) hi.z() = lo.z();  // flat
    double bb = 1e300;
    for (size_t i = 0; i < 2000; ++i) bb = std::min(bb, box_point(lo, hi, at(pts, i)));
    EXPECT_NEAR(o.box_distance(lo, hi), bb, 1e-12);
  }
}

TEST(Obstacles, KeepsTheLastKScans) {
  cavern::Scan s1, s2, s3;
  s1.points_world = {0, 0, 0};
  s2.points_world = {10, 0, 0, 11, 0, 0};
  s3.points_world = {20, 0, 0};
  Obstacles o;
  o.update(s1, 2);
  EXPECT_EQ(o.size(), 1u);
  o.update(s2, 2);
  EXPECT_EQ(o.size(), 3u);
  EXPECT_NEAR(o.nearest({0, 0, 0}), 0, 0);
  o.update(s3, 2);
  EXPECT_EQ(o.size(), 3u);
  EXPECT_NEAR(o.nearest({0, 0, 0}), 10, 1e-12);
  o.update(s3, 1);
  EXPECT_EQ(o.size(), 1u);
  EXPECT_EQ(o.abi().count, 1u);
  EXPECT_EQ(o.abi().points, o.points().data());
}
