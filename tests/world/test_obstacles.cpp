#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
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
// 300 random queries of every kind against a brute force over pts (= o.points(); without
// extra, its first sensed_size() points).
void expect_brute_force(const Obstacles& o, const std::vector<double>& pts, uint64_t seed,
                        bool extra = true) {
  const size_t n = pts.size() / 3;
  ASSERT_EQ(extra ? o.size() : o.sensed_size(), n);
  const cavern_obstacles& abi = extra ? o.abi() : o.sensed_abi();
  ASSERT_EQ(abi.count, n);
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
    EXPECT_NEAR(o.nearest(p, &idx, extra), best, 1e-12);
    EXPECT_EQ(idx, bi);
    // box distance, boxes of assorted shapes, some containing points
    const Eigen::Vector3d half(s(rng), s(rng), 0.1 * s(rng));
    const Eigen::Vector3d lo = p - half, hi = p + half;
    double bb = 1e300;
    for (size_t i = 0; i < n; ++i) bb = std::min(bb, box_point(lo, hi, at(pts, i)));
    EXPECT_NEAR(o.box_distance(lo, hi, extra), bb, 1e-12);
    const double lo_a[3] = {lo.x(), lo.y(), lo.z()}, hi_a[3] = {hi.x(), hi.y(), hi.z()};
    EXPECT_NEAR(abi.box_distance(abi.ctx, lo_a, hi_a), bb, 1e-12);
    EXPECT_EQ(o.any_in_box(lo, hi, extra), bb == 0);
    if (n > 0) {  // a small box with a point on its face: in; moved off by 1e-9: out
      const Eigen::Vector3d c = at(pts, bi), e(0.02, 0.03, 0.01);
      EXPECT_TRUE(o.any_in_box(c, c + e, extra));
      EXPECT_TRUE(o.any_in_box(c - e, c, extra));
      const Eigen::Vector3d off(1e-9, 0, 0);
      double gap = 1e300;
      for (size_t i = 0; i < n; ++i)
        gap = std::min(gap, box_point(c + off, c + off + e, at(pts, i)));
      EXPECT_EQ(o.any_in_box(c + off, c + off + e, extra), gap == 0);
    }
    const double p_a[3] = {p.x(), p.y(), p.z()};
    EXPECT_NEAR(abi.nearest(abi.ctx, p_a, nullptr), best, 1e-12);
    // radius, nearest first
    const double r = s(rng);
    std::vector<std::pair<double, size_t>> in;
    for (size_t i = 0; i < n; ++i) {
      const double d = (at(pts, i) - p).norm();
      if (d <= r) in.emplace_back(d, i);
    }
    std::sort(in.begin(), in.end());
    std::vector<size_t> out(8);
    const size_t total = o.within(p, r, out.data(), out.size(), extra);
    EXPECT_EQ(total, in.size());
    for (size_t i = 0; i < std::min(total, out.size()); ++i)
      EXPECT_NEAR((at(pts, out[i]) - p).norm(), in[i].first, 1e-12);
    // k nearest
    std::vector<double> all(n);
    for (size_t i = 0; i < n; ++i) all[i] = (at(pts, i) - p).norm();
    std::sort(all.begin(), all.end());
    size_t kn[6];
    const size_t got = o.k_nearest(p, 6, kn, extra);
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

namespace {
cavern::Scan scan_k(uint64_t k) {
  cavern::Scan s;
  if (k % 11 != 3) {  // some scans are empty
    s.points_world = random_cloud(k % 7 == 5 ? 1 : 150 + 20 * (k % 5), 50 + k, k % 2 ? 4 : 9);
    for (size_t i = 0; i < s.points_world.size(); i += 3) s.points_world[i] += 0.5 * double(k % 20);
  }
  return s;
}
}  // namespace

// Several scans: the queries still equal a brute force over all kept points, and indices
// refer to the concatenation oldest first. Scans overlap, are apart, or are empty. The forest
// merges scan trees whose oldest scans may have left the window (with b^(l+1) - b^l < keep <
// b^(l+1): keep 13 for the default 4 and 16, keep 3 for base 2), and drops trees that have
// left it whole; with these windows and shapes every case is reached, and switching to one
// tree (windowed = false) and back rebuilds the forest.
TEST(Obstacles, MultiScanQueriesEqualBruteForce) {
  struct Case {
    int keep;
    Obstacles::Shape shape;
    uint64_t scans;
  };
  for (const Case& c :
       {Case{1, {}, 6}, Case{4, {}, 12}, Case{10, {}, 40}, Case{30, {}, 45}, Case{13, {}, 40},
        Case{3, {2, 4}, 20}, Case{7, {2, 4}, 25}, Case{5, {3, 9}, 25}}) {
    Obstacles o(c.shape);
    std::deque<std::vector<double>> kept;
    for (uint64_t k = 0; k < c.scans; ++k) {
      const cavern::Scan s = scan_k(k);
      const bool windowed = !(c.keep == 10 && (k == 20 || k == 21));
      o.update(s, c.keep, windowed);
      kept.push_back(s.points_world);
      if (kept.size() > size_t(c.keep)) kept.pop_front();
      std::vector<double> all;
      for (const auto& v : kept) all.insert(all.end(), v.begin(), v.end());
      ASSERT_EQ(o.points(), all);
      SCOPED_TRACE(testing::Message() << "keep " << c.keep << " scan " << k);
      if (all.empty())
        EXPECT_TRUE(std::isinf(o.nearest({0, 0, 0})));
      else if (k % 3 == 0 || k + 4 > c.scans)
        expect_brute_force(o, all, 200 + k);
    }
  }
}

// The rebuild work: with the default shape (base 4, trees of up to 16 scans) each point goes
// into at most 3 tree builds however many scans are kept, against K for one tree rebuilt over
// the window and about sqrt(2K) for session 4's two trees (7.4 for K = 30); a query visits at
// most K/16 + 1 + 3 + 3 trees.
TEST(Obstacles, RebuildWorkIsBoundedWhateverTheWindow) {
  const size_t per_scan = 100, scans = 400;
  for (int keep : {10, 30, 100}) {
    Obstacles o;
    size_t max_trees = 0;
    for (uint64_t k = 0; k < scans; ++k) {
      cavern::Scan s;
      s.points_world = random_cloud(per_scan, k);
      o.update(s, keep);
      max_trees = std::max(max_trees, o.trees());
    }
    const double per_point = double(o.points_indexed()) / double(per_scan * scans);
    SCOPED_TRACE(testing::Message() << "keep " << keep);
    EXPECT_LE(per_point, 3.0);
    // Scans leave a 10-scan window before four trees of 4 are there to merge.
    EXPECT_GT(per_point, keep == 10 ? 1.9 : 2.8);
    EXPECT_LE(max_trees, size_t(keep) / 16 + 7);
  }
  Obstacles whole;
  for (uint64_t k = 0; k < 20; ++k) {
    cavern::Scan s;
    s.points_world = random_cloud(per_scan, k);
    whole.update(s, 1);
    EXPECT_EQ(whole.trees(), 1u);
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
    EXPECT_EQ(single.trees(), 1u);
    expect_brute_force(single, single.points(), 900 + k);
  }
  EXPECT_EQ(single.points_indexed(), expected);
}

// set_points() replaces the cloud; the next scan replaces it again.
TEST(Obstacles, SetPointsThenAScan) {
  Obstacles o;
  cavern::Scan s;
  s.points_world = {5, 0, 0};
  o.update(s, 3);
  o.set_points({0, 0, 0, 1, 0, 0});
  EXPECT_EQ(o.size(), 2u);
  EXPECT_NEAR(o.nearest({0.2, 0, 0}), 0.2, 1e-12);
  o.update(s, 3);
  EXPECT_EQ(o.size(), 1u);
  EXPECT_NEAR(o.nearest({0.2, 0, 0}), 4.8, 1e-12);
  expect_brute_force(o, o.points(), 7);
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
  EXPECT_EQ(o.abi().points, o.data());
}

namespace {
cavern::Scan scan_from(std::vector<double> pts, Eigen::Vector3d origin) {
  cavern::Scan s;
  s.points_world = std::move(pts);
  for (size_t i = 0; i < s.points_world.size(); i += 3)
    s.origins.insert(s.origins.end(), {origin.x(), origin.y(), origin.z()});
  return s;
}
}  // namespace

// The near memory keeps the points of expired scans within its radius of the newest sensor
// origin, one per voxel, after the window; without it they are gone.
TEST(Obstacles, NearMemoryKeepsExpiredPointsNearTheSensor) {
  const cavern::Scan a = scan_from({0.5, 0, 0, 0.52, 0, 0, 3, 0, 0}, {0, 0, 0});
  const cavern::Scan b = scan_from({0, 2, 0}, {0, 0, 0});
  const cavern::Scan c = scan_from({0, -2, 0}, {0.2, 0, 0});
  const cavern::Scan d = scan_from({5, 2, 0}, {5, 0, 0});
  Obstacles plain, o;
  o.set_near_memory(1.0, 0.05);
  for (Obstacles* x : {&plain, &o}) x->update(a, 1), x->update(b, 1);
  EXPECT_EQ(plain.points(), (std::vector<double>{0, 2, 0}));
  EXPECT_NEAR(plain.nearest({0.6, 0, 0}), std::hypot(0.6, 2.0), 1e-12);
  // 0.52 shares 0.5's voxel; 3 m is beyond the radius.
  EXPECT_EQ(o.points(), (std::vector<double>{0, 2, 0, 0.5, 0, 0}));
  EXPECT_EQ(o.near_size(), 1u);
  size_t idx = 9;
  EXPECT_NEAR(o.nearest({0.6, 0, 0}, &idx), 0.1, 1e-12);
  EXPECT_EQ(idx, 1u);
  EXPECT_NEAR(o.box_distance({0.55, -1, -1}, {0.7, 1, 1}), 0.05, 1e-12);
  EXPECT_EQ(o.abi().count, 2u);
  // b expires 2.01 m from the new origin: dropped; the memory point is 0.3 m away: kept.
  o.update(c, 1);
  EXPECT_EQ(o.points(), (std::vector<double>{0, -2, 0, 0.5, 0, 0}));
  // One tree over the window holds the memory too.
  o.update(c, 1, false);
  EXPECT_EQ(o.points(), (std::vector<double>{0, -2, 0, 0.5, 0, 0}));
  EXPECT_NEAR(o.nearest({0.6, 0, 0}), 0.1, 1e-12);
  expect_brute_force(o, o.points(), 11);
  // The sensor moves away: the memory empties.
  o.update(d, 1);
  EXPECT_EQ(o.points(), (std::vector<double>{5, 2, 0}));
  EXPECT_EQ(o.near_size(), 0u);
  o.set_points({1, 1, 1});
  EXPECT_EQ(o.near_size(), 0u);
  EXPECT_EQ(o.size(), 1u);
}

// With the memory on, the queries still equal a brute force over points() for forests and
// single trees, and the memory holds only expired points within the radius, one per voxel.
TEST(Obstacles, NearMemoryQueriesEqualBruteForce) {
  for (const int keep : {1, 4, 13}) {
    Obstacles o;
    const double radius = 3.0, voxel = 0.4;
    o.set_near_memory(radius, voxel);
    std::deque<std::vector<double>> kept;
    std::vector<double> expired;
    Eigen::Vector3d origin(0, 0, 0);  // the last non-empty scan's: empty ones carry none
    for (uint64_t k = 0; k < 40; ++k) {
      cavern::Scan s = scan_k(k);
      if (!s.points_world.empty()) origin = {0.3 * double(k % 9), 0.5, -0.2};
      s = scan_from(s.points_world, origin);
      o.update(s, keep, k % 10 != 7);
      kept.push_back(s.points_world);
      if (kept.size() > size_t(keep)) {
        expired.insert(expired.end(), kept.front().begin(), kept.front().end());
        kept.pop_front();
      }
      std::vector<double> window;
      for (const auto& v : kept) window.insert(window.end(), v.begin(), v.end());
      const std::vector<double> all = o.points();
      SCOPED_TRACE(testing::Message() << "keep " << keep << " scan " << k);
      ASSERT_EQ(all.size(), window.size() + 3 * o.near_size());
      ASSERT_TRUE(std::equal(window.begin(), window.end(), all.begin()));
      std::vector<std::array<long, 3>> voxels;
      for (size_t i = window.size(); i < all.size(); i += 3) {
        const Eigen::Vector3d p(all[i], all[i + 1], all[i + 2]);
        EXPECT_LE((p - origin).norm(), radius);
        bool was_sensed = false;
        for (size_t j = 0; j < expired.size() && !was_sensed; j += 3)
          was_sensed = expired[j] == p.x() && expired[j + 1] == p.y() && expired[j + 2] == p.z();
        EXPECT_TRUE(was_sensed);
        voxels.push_back({long(std::floor(p.x() / voxel)), long(std::floor(p.y() / voxel)),
                          long(std::floor(p.z() / voxel))});
      }
      std::sort(voxels.begin(), voxels.end());
      EXPECT_EQ(std::adjacent_find(voxels.begin(), voxels.end()), voxels.end());
      bool some_near = false;
      for (size_t j = 0; j < expired.size() && !some_near; j += 3)
        some_near =
            (Eigen::Vector3d(expired[j], expired[j + 1], expired[j + 2]) - origin).norm() < radius;
      EXPECT_EQ(o.near_size() > 0, some_near);
      if (!all.empty() && k % 4 == 0) expect_brute_force(o, all, 300 + k);
    }
  }
}

TEST(Obstacles, ExtraPointsAreSearchedByAbiAndNotBySensedAbi) {
  for (const bool windowed : {true, false}) {
    Obstacles o;
    o.set_near_memory(3.0, 0.4);
    std::vector<double> sensed;
    for (uint64_t k = 0; k < 12; ++k) {
      cavern::Scan s = scan_from(scan_k(k).points_world, {0.3 * double(k % 5), 0.5, -0.2});
      o.update(s, 4, windowed);
      ASSERT_EQ(o.extra_size(), 0u);  // update() drops them
      sensed = o.points();
      const std::vector<double> extra = random_cloud(50 + 10 * k, 900 + k, 12);
      o.set_extra(extra);
      SCOPED_TRACE(testing::Message() << "windowed " << windowed << " scan " << k);
      ASSERT_EQ(o.extra_size(), extra.size() / 3);
      ASSERT_EQ(o.sensed_size(), sensed.size() / 3);
      std::vector<double> all = sensed;
      all.insert(all.end(), extra.begin(), extra.end());
      ASSERT_EQ(o.points(), all);  // the extra points follow the measured ones
      if (k % 3 == 0) {
        expect_brute_force(o, all, 500 + k, true);
        expect_brute_force(o, sensed, 600 + k, false);
      }
    }
    o.set_extra({});
    EXPECT_EQ(o.size(), o.sensed_size());
    o.set_points(random_cloud(30, 7));
    EXPECT_EQ(o.extra_size(), 0u);
  }
}
