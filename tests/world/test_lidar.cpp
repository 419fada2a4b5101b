#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numeric>

#include "world/lidar.hpp"
#include "world/synthetic.hpp"
#include "world/world.hpp"

using cavern::Lidar;
using cavern::LidarConfig;
using cavern::RayStatus;
using cavern::Scan;
using cavern::World;
namespace syn = cavern::synthetic;

namespace {

std::shared_ptr<const World> box_room() {
  static auto w = [] {
    const syn::Mesh m = syn::box({-5, -4, -3}, {5, 4, 3}, 4);
    return World::from_triangles(m.vertices, m.indices, "box_room");
  }();
  return w;
}

Eigen::Isometry3d pose(const Eigen::Vector3d& p, double yaw_deg = 0, double pitch_deg = 0,
                       double roll_deg = 0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double k = M_PI / 180;
  T.linear() = (Eigen::AngleAxisd(yaw_deg * k, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * k, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * k, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = p;
  return T;
}

// Exit distance of a ray from inside the axis-aligned box.
double box_exit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                const Eigen::Vector3d& hi) {
  double t = 1e300;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0) t = std::min(t, (hi[a] - o[a]) / d[a]);
    if (d[a] < 0) t = std::min(t, (lo[a] - o[a]) / d[a]);
  }
  return t;
}

LidarConfig noiseless() {
  LidarConfig c;
  c.range_noise_std_m = 0;
  return c;
}

Eigen::Vector3d v3(const std::vector<double>& v, size_t i) {
  return {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
}

}  // namespace

TEST(LidarConfig, DefaultsAreVlp16) {
  const LidarConfig c = cavern::lidar_param_table().parse(cavern::Json::object());
  EXPECT_EQ(c.channels, 16);
  EXPECT_EQ(c.azimuth_steps, 1800);
  EXPECT_DOUBLE_EQ(c.rate_hz, 10);
  EXPECT_DOUBLE_EQ(c.max_range_m, 100);
  EXPECT_DOUBLE_EQ(c.min_range_m, 0.3);
  EXPECT_DOUBLE_EQ(c.range_noise_std_m, 0.03);
  const auto e = c.elevations();
  ASSERT_EQ(e.size(), 16u);
  EXPECT_DOUBLE_EQ(e.front(), -15);
  EXPECT_DOUBLE_EQ(e.back(), 15);
  EXPECT_NEAR(e[1] - e[0], 2.0, 1e-12);
}

TEST(LidarConfig, ParsesTheScenarioKeys) {
  const auto j = cavern::Json::parse(R"({"channels": 16, "vertical_fov_deg": [-15, 15],
      "azimuth_steps": 900, "rate_hz": 20, "min_range_m": 0.5, "max_range_m": 30,
      "range_noise_std_m": 0.01, "dropout": 0.1,
      "mount": {"translation": [0, 0, 0.1], "rpy_deg": [0, 10, 0]}})");
  const LidarConfig c = cavern::lidar_param_table().parse(j, "/sensors/lidar");
  EXPECT_EQ(c.azimuth_steps, 900);
  EXPECT_DOUBLE_EQ(c.dropout, 0.1);
  EXPECT_DOUBLE_EQ(c.mount_translation[2], 0.1);
  EXPECT_NEAR((c.mount().translation() - Eigen::Vector3d(0, 0, 0.1)).norm(), 0, 1e-15);
  const auto e2 =
      cavern::lidar_param_table().parse(cavern::Json::parse(R"({"elevations_deg": [3, -1, 7]})"));
  EXPECT_EQ(e2.elevations(), (std::vector<double>{-1, 3, 7}));
}

TEST(LidarConfig, ErrorsNameTheKey) {
  auto err = [](const char* text) {
    try {
      cavern::lidar_param_table().parse(cavern::Json::parse(text), "/sensors/lidar");
    } catch (const cavern::ParamError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err(R"({"chanels": 16})").rfind("/sensors/lidar/chanels:", 0), 0u);
  EXPECT_EQ(
      err(R"({"mount": {"translation": [0, 0]}})").rfind("/sensors/lidar/mount/translation:", 0),
      0u);
  EXPECT_EQ(err(R"({"mount": {"xyz": 1}})").rfind("/sensors/lidar/mount/xyz:", 0), 0u);
  EXPECT_EQ(err(R"({"dropout": 1.5})").rfind("/sensors/lidar/dropout:", 0), 0u);
  EXPECT_EQ(err(R"({"min_range_m": 5, "max_range_m": 2})").rfind("/sensors/lidar/min_range_m:", 0),
            0u);
  EXPECT_EQ(err(R"({"vertical_fov_deg": [10, -10]})").rfind("/sensors/lidar/vertical_fov_deg:", 0),
            0u);
  EXPECT_EQ(err(R"({"channels": 0})").rfind("/sensors/lidar/channels:", 0), 0u);
}

TEST(Lidar, BoxRoomRangesAreExact) {
  auto w = box_room();
  LidarConfig c = noiseless();
  c.mount_translation = {0.05, -0.02, 0.1};
  c.mount_rpy_deg = {3, -4, 20};
  Lidar lidar(c, w, 2, 1);
  const Eigen::Isometry3d body = pose({0.3, -0.2, 0.1}, 30, 5, -7);
  const Scan s = lidar.scan(0, [&](double) { return body; });
  EXPECT_EQ(s.rays, 16u * 1800u);
  ASSERT_EQ(s.count(), s.rays);  // a closed room: every ray returns
  EXPECT_EQ(s.miss_count(), 0u);
  const Eigen::Isometry3d T = body * c.mount();
  double worst = 0;
  for (size_t i = 0; i < s.count(); ++i) {
    const Eigen::Vector3d o = v3(s.origins, i), pw = v3(s.points_world, i);
    const Eigen::Vector3d d = (pw - o).normalized();
    const double truth = box_exit(o, d, {-5, -4, -3}, {5, 4, 3});
    worst = std::max(worst, std::abs(s.ranges[i] - truth));
    EXPECT_NEAR((pw - o).norm(), s.ranges[i], 1e-9);
    EXPECT_NEAR((T * v3(s.points_sensor, i) - pw).norm(), 0, 1e-9);
    EXPECT_NEAR((o - T.translation()).norm(), 0, 1e-12);
  }
  EXPECT_LT(worst, 1e-6);
  // Ray directions in the sensor frame follow the channel elevation and column azimuth.
  const size_t ray = s.point_ray[100 * 16 + 3];
  const Eigen::Vector3d ps = v3(s.points_sensor, 100 * 16 + 3).normalized();
  EXPECT_EQ(ray, 100u * 16u + 3u);
  EXPECT_NEAR(std::asin(ps.z()) * 180 / M_PI, -15 + 2 * 3, 1e-9);
  EXPECT_NEAR(std::atan2(ps.y(), ps.x()) * 180 / M_PI, 100 * 0.2, 1e-9);
}

// Ray-triangle intersection (own analytic ray/plane + inside test).
static bool ray_tri(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                    const Eigen::Vector3d& b, const Eigen::Vector3d& c, double* t) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double den = n.dot(d);
  if (std::abs(den) < 1e-300) return false;
  const double s = n.dot(a - o) / den;
  if (s < 0) return false;
  const Eigen::Vector3d x = o + s * d;
  const double nn = n.squaredNorm();
  const double l0 = (c - b).cross(x - b).dot(n) / nn, l1 = (a - c).cross(x - c).dot(n) / nn;
  const double l2 = 1 - l0 - l1;
  const double eps = 1e-9;
  if (l0 < -eps || l1 < -eps || l2 < -eps) return false;
  *t = s;
  return true;
}

TEST(Lidar, SphereRangesMatchTheTessellation) {
  const syn::Mesh m = syn::icosphere({1, 2, 3}, 10, 3);  // 1280 triangles
  auto w = World::from_triangles(m.vertices, m.indices, "sphere");
  LidarConfig c = noiseless();
  c.azimuth_steps = 360;
  Lidar lidar(c, w, 2, 1);
  const Eigen::Isometry3d body = pose({2.5, 0.5, 4}, -40, 10, 3);
  const Scan s = lidar.scan(0, [&](double) { return body; });
  ASSERT_EQ(s.count(), s.rays);
  double worst = 0;
  for (size_t i = 0; i < s.count(); ++i) {
    const Eigen::Vector3d o = v3(s.origins, i);
    const Eigen::Vector3d d = (v3(s.points_world, i) - o).normalized();
    double best = 1e300;
    for (size_t k = 0; k < w->triangle_count(); ++k) {
      const auto t = w->triangle(k);
      double tt;
      if (ray_tri(o, d, t[0], t[1], t[2], &tt)) best = std::min(best, tt);
    }
    worst = std::max(worst, std::abs(best - s.ranges[i]));
    // And within the tessellation error of the true sphere.
    const Eigen::Vector3d x = o + d * s.ranges[i];
    EXPECT_LT((x - Eigen::Vector3d(1, 2, 3)).norm(), 10 + 1e-9);
    EXPECT_GT((x - Eigen::Vector3d(1, 2, 3)).norm(), 9.9);
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(Lidar, NoiseMeanAndStd) {
  auto w = box_room();
  LidarConfig c;
  c.range_noise_std_m = 0.03;
  c.azimuth_steps = 6250;  // 16 * 6250 = 100,000 rays
  Lidar lidar(c, w, 2, 42);
  const Eigen::Isometry3d body = pose({0.5, 0.25, -0.5}, 10);
  const Scan s = lidar.scan(0, [&](double) { return body; });
  ASSERT_EQ(s.count(), 100000u);
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < s.count(); ++i) {
    const Eigen::Vector3d o = v3(s.origins, i);
    const Eigen::Vector3d d = (v3(s.points_world, i) - o).normalized();
    const double e = s.ranges[i] - box_exit(o, d, {-5, -4, -3}, {5, 4, 3});
    sum += e;
    sum2 += e * e;
  }
  const double n = double(s.count()), mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0, 4 * 0.03 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.03, 0.03 * 0.015);
}

TEST(Lidar, DropoutRate) {
  auto w = box_room();
  LidarConfig c = noiseless();
  c.dropout = 0.1;
  c.azimuth_steps = 6250;
  Lidar lidar(c, w, 2, 3);
  const Scan s = lidar.scan(0, [&](double) { return pose({0, 0, 0}); });
  size_t dropped = 0;
  for (uint8_t st : s.status) dropped += st == uint8_t(RayStatus::Dropout);
  EXPECT_EQ(dropped + s.count(), s.rays);
  EXPECT_EQ(s.miss_count(), 0u);  // dropped rays are not free-space misses
  EXPECT_NEAR(double(dropped) / double(s.rays), 0.1, 0.004);
}

TEST(Lidar, MissesAndMinRange) {
  // An open box (floor only, 1 m below): upward rays miss, downward ones hit.
  const syn::Mesh m = syn::box({-50, -50, -1.01}, {50, 50, -1}, 1);
  auto w = World::from_triangles(m.vertices, m.indices);
  LidarConfig c = noiseless();
  c.max_range_m = 30;
  c.min_range_m = 1.2;
  c.elevations_deg = {-60, -2, 10};
  c.azimuth_steps = 100;
  Lidar lidar(c, w, 1, 1);
  const Scan s = lidar.scan(0, [&](double) { return pose({0, 0, 0}); });
  size_t hit = 0, too_near = 0, miss = 0;
  for (size_t r = 0; r < s.rays; ++r) {
    const int ch = int(r % 3);
    const auto st = RayStatus(s.status[r]);
    if (ch == 0) {
      EXPECT_EQ(st, RayStatus::TooNear);
    }  // 1 / sin(60 deg) = 1.155 m < 1.2 m
    if (ch == 1) {
      EXPECT_EQ(st, RayStatus::Hit);
    }  // 1 / sin(2 deg) = 28.65 m < 30 m
    if (ch == 2) {
      EXPECT_EQ(st, RayStatus::NoReturn);
    }  // upward
    hit += st == RayStatus::Hit, too_near += st == RayStatus::TooNear,
        miss += st == RayStatus::NoReturn;
  }
  EXPECT_EQ(hit, 100u);
  EXPECT_EQ(too_near, 100u);
  EXPECT_EQ(miss, 100u);
  ASSERT_EQ(s.count(), 100u);
  for (size_t i = 0; i < s.count(); ++i)
    EXPECT_NEAR(s.ranges[i], 1.0 / std::sin(2 * M_PI / 180), 1e-9);
  ASSERT_EQ(s.miss_count(), 100u);
  const auto abi = s.abi();
  EXPECT_EQ(abi.miss_count, 100u);
  EXPECT_EQ(abi.count, 100u);
  EXPECT_EQ(abi.points, s.points_world.data());
  EXPECT_DOUBLE_EQ(abi.max_range_m, 30);
  for (size_t i = 0; i < s.miss_count(); ++i) EXPECT_NEAR(v3(s.miss_dirs, i).norm(), 1, 1e-12);
}

TEST(Lidar, MovingSensorShowsSkew) {
  auto w = box_room();
  LidarConfig c = noiseless();
  c.elevations_deg = {0};
  Lidar lidar(c, w, 2, 1);
  const double v = 5, t0 = 2.0;
  const Eigen::Vector3d p0(0, -2, 0);
  const Scan s =
      lidar.scan(t0, [&](double t) { return pose(p0 + Eigen::Vector3d(0, v * (t - t0), 0)); });
  ASSERT_EQ(s.count(), 1800u);
  const double dt = 0.1 / 1800;
  // First column: azimuth 0, at t0, from p0: hits x = 5 at y = -2.
  EXPECT_DOUBLE_EQ(s.times.front(), t0);
  EXPECT_NEAR((v3(s.points_world, 0) - Eigen::Vector3d(5, -2, 0)).norm(), 0, 1e-9);
  // Last column: azimuth -0.2 deg, at t0 + 1799 dt, from y = -2 + 5 * 1799 dt.
  const double tl = t0 + 1799 * dt, yl = -2 + v * 1799 * dt;
  EXPECT_NEAR(s.times.back(), tl, 1e-12);
  EXPECT_NEAR(v3(s.origins, 1799).y(), yl, 1e-12);
  const double az = 2 * M_PI * 1799 / 1800;
  EXPECT_NEAR((v3(s.points_world, 1799) - Eigen::Vector3d(5, yl + 5 * std::tan(az), 0)).norm(), 0,
              1e-9);
  // The skew between the first and last column: 0.5 m less one column.
  EXPECT_NEAR(v3(s.origins, 1799).y() - v3(s.origins, 0).y(), v * 0.1 * 1799 / 1800, 1e-12);
  EXPECT_DOUBLE_EQ(s.t_end, t0 + 0.1);
  EXPECT_DOUBLE_EQ(lidar.period(), 0.1);
}

static bool same(const Scan& a, const Scan& b) {
  auto eq = [](const auto& x, const auto& y) {
    return x.size() == y.size() &&
           (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  return a.rays == b.rays && eq(a.status, b.status) && eq(a.points_world, b.points_world) &&
         eq(a.points_sensor, b.points_sensor) && eq(a.origins, b.origins) && eq(a.times, b.times) &&
         eq(a.ranges, b.ranges) && eq(a.point_ray, b.point_ray) && eq(a.miss_dirs, b.miss_dirs) &&
         eq(a.miss_origins, b.miss_origins);
}

TEST(Lidar, ThreadCountDoesNotChangeTheScan) {
  const syn::Mesh m = syn::noisy_tube(30000, 60, 1.5, 2);
  auto w = World::from_triangles(m.vertices, m.indices);
  LidarConfig c;  // noise on
  c.dropout = 0.05;
  c.max_range_m = 8;  // some misses along the tube
  auto path = [](double t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = syn::noisy_tube_centre(60, 0.2 + 0.01 * t);
    T.linear() = Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return T;
  };
  Lidar l1(c, w, 1, 99), l2(c, w, 2, 99), l4(c, w, 4, 99);
  for (int k = 0; k < 2; ++k) {
    const Scan a = l1.scan(0.1 * k, path), b = l2.scan(0.1 * k, path), d = l4.scan(0.1 * k, path);
    EXPECT_TRUE(same(a, b));
    EXPECT_TRUE(same(a, d));
    EXPECT_GT(a.miss_count(), 0u);
    EXPECT_GT(a.count(), a.rays / 2);
  }
  // Another seed gives other noise; the next scan index too.
  Lidar other(c, w, 2, 100);
  const Scan x = other.scan(0, path);
  Lidar again(c, w, 2, 99);
  const Scan y = again.scan(0, path);
  EXPECT_FALSE(same(x, y));
  const Scan y2 = again.scan(0, path);
  EXPECT_FALSE(same(y, y2));
  EXPECT_EQ(y2.index, 1u);
}
