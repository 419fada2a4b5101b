// A spinning multi-channel LIDAR (Velodyne-like) cast with Bullet rays against the World.
//
// Model. The sensor frame is the body frame times the mount pose (x forward, z up). One scan
// is one revolution of `azimuth_steps` columns; column i points at azimuth 2*pi*i/steps
// (counter-clockwise about the sensor z axis, column 0 along +x) and is cast at
// t_i = t_start + i * period / azimuth_steps from body_pose_at(t_i) * mount, so a moving
// vehicle sees the skew a real spinning sensor shows. Each column has one ray per channel at
// the channel's elevation. Ray index = column * channels + channel.
//
// Returns and misses. A ray returns a point if it hits the mesh within max_range_m, is not
// dropped (probability `dropout`) and its noisy range (true range + N(0, range_noise_std_m))
// is at least min_range_m. Rays with no hit within max range are misses, listed in miss_dirs
// and miss_origins (free space for mapping). Dropped rays and too-near returns are flagged in
// `status` but listed nowhere else (they tell nothing about free space).
//
// Determinism. Noise and dropout come from a counter-based hash of (seed, scan index, ray
// index), so a scan does not depend on the thread count or on the order rays are cast in.
#ifndef CAVERN_WORLD_LIDAR_HPP
#define CAVERN_WORLD_LIDAR_HPP

#include <cavern/plugin_abi.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cavern/params.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "world/world.hpp"

namespace cavern {

// sensors.lidar in the scenario (DESIGN.md). Defaults: Velodyne VLP-16.
struct LidarConfig {
  int channels = 16;
  std::vector<double> vertical_fov_deg{-15, 15};  // [lowest, highest] channel elevation
  std::vector<double> elevations_deg{};           // if set, overrides channels and fov
  int azimuth_steps = 1800;                       // columns per revolution
  double rate_hz = 10;                            // revolutions per second
  double min_range_m = 0.3;
  double max_range_m = 100;
  double range_noise_std_m = 0.03;
  double dropout = 0;                              // probability that a ray returns nothing
  std::vector<double> mount_translation{0, 0, 0};  // "mount": {"translation", "rpy_deg"}
  std::vector<double> mount_rpy_deg{0, 0, 0};

  // Channel elevations in degrees, lowest first (from elevations_deg or channels and fov).
  std::vector<double> elevations() const;
  // Body-to-sensor pose: R = Rz(yaw) Ry(pitch) Rx(roll) of mount_rpy_deg, then the translation.
  Eigen::Isometry3d mount() const;
};

// Keys: channels, vertical_fov_deg, elevations_deg, azimuth_steps, rate_hz, min_range_m,
// max_range_m, range_noise_std_m, dropout, mount {translation, rpy_deg}.
const ParamTable<LidarConfig>& lidar_param_table();

enum class RayStatus : uint8_t {
  Hit = 0,       // returned a point
  NoReturn = 1,  // nothing within max range: listed as a miss
  Dropout = 2,   // randomly dropped
  TooNear = 3,   // measured range below min_range_m
};

struct Scan {
  uint64_t index = 0;  // 0 for the first scan of a Lidar
  double t_start = 0, t_end = 0;
  double max_range_m = 0;
  int channels = 0, columns = 0;
  size_t rays = 0;              // channels * columns
  std::vector<uint8_t> status;  // RayStatus per ray

  // Returned points, in ray order.
  std::vector<double> points_world;   // 3n
  std::vector<double> points_sensor;  // 3n, sensor frame at the point's time
  std::vector<double> origins;        // 3n, sensor origin in world at the point's time
  std::vector<double> times;          // n, s
  std::vector<double> ranges;         // n, measured range (m)
  std::vector<uint32_t> point_ray;    // n, ray index of each point

  // Misses (RayStatus::NoReturn), in ray order.
  std::vector<double> miss_dirs;     // 3m unit directions, world
  std::vector<double> miss_origins;  // 3m
  std::vector<double> miss_times;    // m

  size_t count() const { return times.size(); }
  size_t miss_count() const { return miss_times.size(); }
  // A view for plugins; valid while this Scan lives and is not modified.
  cavern_scan abi() const;
};

class Lidar {
 public:
  // threads <= 0: all hardware threads. Throws std::invalid_argument on an invalid config.
  Lidar(const LidarConfig& config, std::shared_ptr<const World> world, int threads = 0,
        uint64_t seed = 0);
  ~Lidar();

  double period() const { return 1.0 / config_.rate_hz; }
  const LidarConfig& config() const { return config_; }
  int threads() const { return threads_; }
  uint64_t scans_done() const { return next_index_; }
  // How rays are cast (default RayMethod::Fast). CollisionWorld forces one thread.
  void set_ray_method(RayMethod m) { method_ = m; }

  // One revolution starting at t_start. body_pose_at(t) gives the body pose in the world; it is
  // called from this thread only, once per column, in increasing t.
  Scan scan(double t_start, const std::function<Eigen::Isometry3d(double t)>& body_pose_at);
  // The same, reusing out's buffers.
  void scan_into(Scan& out, double t_start,
                 const std::function<Eigen::Isometry3d(double t)>& body_pose_at);

 private:
  LidarConfig config_;
  std::shared_ptr<const World> world_;
  int threads_ = 1;
  uint64_t seed_ = 0;
  uint64_t next_index_ = 0;
  RayMethod method_ = RayMethod::Fast;
  std::vector<Eigen::Vector3d> dirs_;  // sensor-frame unit directions per ray
  std::vector<Eigen::Isometry3d> poses_;
  std::vector<double> range_;  // per-ray scratch
  std::vector<uint8_t> status_;
};

// Counter-based random numbers (SplitMix64 finaliser chained over the key words).
uint64_t lidar_hash(uint64_t seed, uint64_t scan, uint64_t ray, uint64_t stream);

}  // namespace cavern

#endif  // CAVERN_WORLD_LIDAR_HPP
