// The sensing of a scenario with a world: the mesh (or a generated, cached cave), the spinning
// LIDAR, the obstacle cloud filters see, the ground-truth monitor and the free-space grid.
#include <time.h>

#include <cmath>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>

#include "cavegen/cavegen.hpp"
#include "cavern/params.hpp"
#include "core/cave_cache.hpp"
#include "core/errors.hpp"
#include "core/random.hpp"
#include "core/sensing.hpp"
#include "core/sensing_null.hpp"
#include "world/lidar.hpp"
#include "world/monitor.hpp"
#include "world/obstacles.hpp"
#include "world/world.hpp"

namespace cavern {
namespace fs = std::filesystem;

static LidarConfig parse_lidar(const Scenario& sc) {
  try {
    return lidar_param_table().parse(*sc.lidar, "/sensors/lidar");
  } catch (const ParamError& e) {
    throw InputError(located(sc.file, "", e.what()));
  }
}

namespace {

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Eigen::Isometry3d pose_of(const double* p, const double* rpy) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return T;
}

struct PoseSample {
  double t;
  double p[3];
  double rpy[3];
};

void write_scan_ply(const Scan& s, const std::string& path) {
  // Binary little-endian PLY: world x, y, z (double), time (double), range (float).
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment cavern LIDAR scan " +
                       std::to_string(s.index) + "\ncomment t " + format_double(s.t_start) +
                       "\nelement vertex " + std::to_string(s.count()) +
                       "\nproperty double x\nproperty double y\nproperty double z\n"
                       "property double t\nproperty float range\nend_header\n";
  std::string body;
  body.reserve(s.count() * 36);
  for (size_t i = 0; i < s.count(); ++i) {
    const double v[4] = {s.points_world[3 * i], s.points_world[3 * i + 1],
                         s.points_world[3 * i + 2], s.times[i]};
    body.append(reinterpret_cast<const char*>(v), sizeof v);
    const float r = static_cast<float>(s.ranges[i]);
    body.append(reinterpret_cast<const char*>(&r), sizeof r);
  }
  write_file_atomic(path, header + body);
}

class WorldSensing final : public Sensing {
 public:
  WorldSensing(const Scenario& sc, double radius, int threads) {
    std::string mesh = sc.world.mesh;
    std::string free_grid = sc.world.free_grid;
    if (!sc.world.cave_preset.empty()) {
      CaveFiles cave = ensure_cave(sc.world.cave_preset, sc.world.cave_seed);
      mesh = cave.ply;
      if (free_grid.empty()) free_grid = cave.free;
      has_start_ = true;
      for (int i = 0; i < 3; ++i) start_[i] = cave.start[static_cast<size_t>(i)];
      start_yaw_deg_ = cave.start_yaw_deg;
    } else if (free_grid.empty()) {
      // A mesh written by `cavern cavegen` has its free grid beside it.
      std::string sib = cavegen::sidecar_path(mesh, ".free");
      std::error_code ec;
      if (fs::is_regular_file(sib, ec)) free_grid = sib;
    }
    MeshTransform tf;
    tf.translation = {sc.world.translation[0], sc.world.translation[1], sc.world.translation[2]};
    tf.rpy_deg = {sc.world.rpy_deg[0], sc.world.rpy_deg[1], sc.world.rpy_deg[2]};
    tf.scale = sc.world.scale;
    world_ = World::load(mesh, tf);
    monitor_ = std::make_unique<Monitor>(world_, radius);
    if (sc.lidar) {
      const LidarConfig cfg = parse_lidar(sc);
      try {
        lidar_ = std::make_unique<Lidar>(cfg, world_, threads,
                                         stream_seed(static_cast<uint64_t>(sc.seed), "lidar"));
      } catch (const std::invalid_argument& e) {
        throw InputError(located(sc.file, "/sensors/lidar", e.what()));
      }
      period_ = lidar_->period();
    }
    keep_scans_ = sc.keep_scans;
    windowed_ = sc.obstacle_index == "windowed";
    obstacles_.set_near_memory(sc.keep_near_m, sc.keep_near_voxel_m);
    if (!free_grid.empty()) {
      cavegen::FreeGrid g = cavegen::load_free_grid(free_grid);
      for (const auto& c : g.free_centres()) free_.insert(free_.end(), c.begin(), c.end());
    }
  }

  bool has_lidar() const override { return lidar_ != nullptr; }

  void record_pose(double t, const double* position, const double* rpy) override {
    if (!lidar_) return;
    PoseSample s{t, {position[0], position[1], position[2]}, {rpy[0], rpy[1], rpy[2]}};
    poses_.push_back(s);
  }

  const cavern_scan* poll_scan(double t) override {
    if (!lidar_) return nullptr;
    const double t_end = scan_start_ + period_;
    if (t + 1e-9 < t_end) return nullptr;
    const double c0 = cpu_now();
    lidar_->scan_into(scan_, scan_start_, [this](double tc) { return pose_at(tc); });
    const double c1 = cpu_now();
    obstacles_.update(scan_, keep_scans_, windowed_);
    cpu_lidar_ += c1 - c0;
    cpu_obstacles_ += cpu_now() - c1;
    scan_start_ = t_end;
    // Keep only the poses the next revolution can need.
    while (poses_.size() > 2 && poses_[1].t <= scan_start_) poses_.pop_front();
    abi_ = scan_.abi();
    ++scans_;
    return &abi_;
  }

  const cavern_obstacles* obstacles() const override { return &obstacles_.abi(); }
  const cavern_obstacles* sensed_obstacles() const override { return &obstacles_.sensed_abi(); }
  bool sensed_in_box(const double* lo, const double* hi) const override {
    return obstacles_.any_in_box({lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}, false);
  }
  void set_extra_obstacles(std::vector<double> points) override {
    const double c0 = cpu_now();
    obstacles_.set_extra(std::move(points));
    cpu_obstacles_ += cpu_now() - c0;
  }

  void monitor_step(double t, const double* p_prev, const double* p, double max_speed) override {
    const double c0 = cpu_now();
    monitor_->step(t, Eigen::Vector3d(p_prev[0], p_prev[1], p_prev[2]),
                   Eigen::Vector3d(p[0], p[1], p[2]), max_speed);
    cpu_monitor_ += cpu_now() - c0;
  }

  GroundTruth monitor() const override {
    GroundTruth g;
    g.enabled = true;
    g.collided = monitor_->collided();
    g.collisions = monitor_->collisions();
    g.first_collision_t = monitor_->first_collision_t();
    const double mc = monitor_->min_clearance();
    g.min_clearance_m = std::isfinite(mc) ? mc : NAN;
    g.exact_queries = static_cast<long>(monitor_->stats().fcl_distance);
    return g;
  }

  double clearance_now() const override { return monitor_->last_clearance(); }

  void save_scan(const std::string& path) const override {
    if (scans_ > 0) write_scan_ply(scan_, path);
  }
  long scans() const override { return scans_; }
  double cpu_lidar_s() const override { return cpu_lidar_; }
  double cpu_obstacles_s() const override { return cpu_obstacles_; }
  double cpu_monitor_s() const override { return cpu_monitor_; }
  size_t triangles() const override { return world_->triangle_count(); }
  bool start_pose(double* position, double* yaw_deg) const override {
    if (!has_start_) return false;
    for (int i = 0; i < 3; ++i) position[i] = start_[i];
    *yaw_deg = start_yaw_deg_;
    return true;
  }
  const std::vector<double>& free_centres() const override { return free_; }

 private:
  // The body pose at time t, linearly interpolated between physics steps (angles unwrapped).
  Eigen::Isometry3d pose_at(double t) const {
    if (poses_.empty()) return Eigen::Isometry3d::Identity();
    if (t <= poses_.front().t) return pose_of(poses_.front().p, poses_.front().rpy);
    if (t >= poses_.back().t) return pose_of(poses_.back().p, poses_.back().rpy);
    size_t lo = 0, hi = poses_.size() - 1;
    while (hi - lo > 1) {
      size_t mid = (lo + hi) / 2;
      (poses_[mid].t <= t ? lo : hi) = mid;
    }
    const PoseSample& a = poses_[lo];
    const PoseSample& b = poses_[hi];
    const double w = (t - a.t) / (b.t - a.t);
    double p[3], rpy[3];
    for (int i = 0; i < 3; ++i) {
      p[i] = a.p[i] + w * (b.p[i] - a.p[i]);
      rpy[i] = a.rpy[i] + w * std::remainder(b.rpy[i] - a.rpy[i], 2 * M_PI);
    }
    return pose_of(p, rpy);
  }

  std::shared_ptr<const World> world_;
  std::unique_ptr<Lidar> lidar_;
  std::unique_ptr<Monitor> monitor_;
  Obstacles obstacles_;
  Scan scan_;
  cavern_scan abi_{};
  std::deque<PoseSample> poses_;
  double period_ = 0.1, scan_start_ = 0;
  int keep_scans_ = 1;
  bool windowed_ = true;
  long scans_ = 0;
  double cpu_lidar_ = 0, cpu_obstacles_ = 0, cpu_monitor_ = 0;
  bool has_start_ = false;
  double start_[3] = {0, 0, 0};
  double start_yaw_deg_ = 0;
  std::vector<double> free_;
};

}  // namespace

void check_sensing_config(const Scenario& sc) {
  if (!sc.lidar) return;
  if (!sc.world.present)
    throw InputError(
        located(sc.file, "/sensors/lidar", "a LIDAR needs a world (world.mesh or world.cave)"));
  parse_lidar(sc);
}

std::unique_ptr<Sensing> make_sensing(const Scenario& sc, double radius, int threads) {
  if (!sc.world.present) {
    if (sc.lidar)
      throw InputError(
          located(sc.file, "/sensors/lidar", "a LIDAR needs a world (world.mesh or world.cave)"));
    return make_null_sensing();
  }
  return std::make_unique<WorldSensing>(sc, radius, threads);
}

}  // namespace cavern
