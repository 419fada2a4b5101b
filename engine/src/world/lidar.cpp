#include "world/lidar.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace cavern {

namespace {
constexpr double kDeg = M_PI / 180.0;

struct MountParams {
  std::vector<double> translation{0, 0, 0};
  std::vector<double> rpy_deg{0, 0, 0};
};
const ParamTable<MountParams>& mount_table() {
  static const ParamTable<MountParams> t{
      vector("translation", &MountParams::translation, "m", "sensor origin in the body frame", 3),
      vector("rpy_deg", &MountParams::rpy_deg, "deg",
             "sensor orientation in the body frame: roll, pitch, yaw (R = Rz Ry Rx)", 3)};
  return t;
}

inline uint64_t mix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
inline double unit_open(uint64_t h) { return (double(h >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)
}  // namespace

uint64_t lidar_hash(uint64_t seed, uint64_t scan, uint64_t ray, uint64_t stream) {
  uint64_t x = mix64(seed ^ 0x243F6A8885A308D3ull);
  x = mix64(x ^ scan);
  x = mix64(x ^ ray);
  return mix64(x ^ stream);
}

std::vector<double> LidarConfig::elevations() const {
  if (!elevations_deg.empty()) {
    std::vector<double> e = elevations_deg;
    std::sort(e.begin(), e.end());
    return e;
  }
  std::vector<double> e(size_t(std::max(channels, 0)));
  const double lo = vertical_fov_deg.at(0), hi = vertical_fov_deg.at(1);
  for (int i = 0; i < channels; ++i)
    e[size_t(i)] = channels == 1 ? 0.5 * (lo + hi) : lo + (hi - lo) * i / (channels - 1);
  return e;
}

Eigen::Isometry3d LidarConfig::mount() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(mount_rpy_deg.at(2) * kDeg, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(mount_rpy_deg.at(1) * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(mount_rpy_deg.at(0) * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() =
      Eigen::Vector3d(mount_translation.at(0), mount_translation.at(1), mount_translation.at(2));
  return T;
}

const ParamTable<LidarConfig>& lidar_param_table() {
  static const ParamTable<LidarConfig> table = [] {
    using C = LidarConfig;
    ParamEntry<C> mount{"mount",
                        "object {translation, rpy_deg}",
                        "m, deg",
                        "mount pose of the sensor in the body frame: {\"translation\": [x, y, z] "
                        "m, \"rpy_deg\": [roll, pitch, yaw] deg}",
                        false,
                        {},
                        {}};
    mount.parse = [](const Json& j, const std::string& ptr, C& out) {
      if (!j.is_object())
        throw ParamError(ptr + ": expected an object, got " + detail::json_kind(j));
      const MountParams m = mount_table().parse(j, ptr);
      out.mount_translation = m.translation;
      out.mount_rpy_deg = m.rpy_deg;
    };
    mount.get = [](const C& c) {
      return Json{{"translation", c.mount_translation}, {"rpy_deg", c.mount_rpy_deg}};
    };
    ParamTable<C> t{
        integer("channels", &C::channels, "", "number of channels (beams)", between(1, 1024)),
        vector("vertical_fov_deg", &C::vertical_fov_deg, "deg",
               "[lowest, highest] channel elevation; channels are spread evenly", 2,
               between(-90, 90)),
        vector("elevations_deg", &C::elevations_deg, "deg",
               "explicit channel elevations; overrides channels and vertical_fov_deg", 0,
               between(-90, 90)),
        integer("azimuth_steps", &C::azimuth_steps, "", "columns per revolution",
                between(1, 1000000)),
        number("rate_hz", &C::rate_hz, "Hz", "revolutions per second", positive()),
        number("min_range_m", &C::min_range_m, "m", "returns nearer than this are discarded",
               non_negative()),
        number("max_range_m", &C::max_range_m, "m", "maximum range", positive()),
        number("range_noise_std_m", &C::range_noise_std_m, "m",
               "standard deviation of the Gaussian range noise", non_negative()),
        number("dropout", &C::dropout, "", "probability that a ray returns nothing", between(0, 1)),
        mount};
    t.with_check([](const C& c, const std::string& base) {
      if (c.vertical_fov_deg[0] > c.vertical_fov_deg[1])
        throw ParamError(base +
                         "/vertical_fov_deg: expected [lowest, highest] with lowest <= highest");
      if (!(c.min_range_m < c.max_range_m))
        throw ParamError(base + "/min_range_m: expected less than max_range_m (" +
                         std::to_string(c.max_range_m) + ")");
    });
    return t;
  }();
  return table;
}

cavern_scan Scan::abi() const {
  cavern_scan s{};
  s.count = count();
  s.points = points_world.data();
  s.origins = origins.data();
  s.times = times.data();
  s.max_range_m = max_range_m;
  s.miss_count = miss_count();
  s.miss_dirs = miss_dirs.data();
  s.miss_origins = miss_origins.data();
  return s;
}

Lidar::Lidar(const LidarConfig& config, std::shared_ptr<const World> world, int threads,
             uint64_t seed)
    : config_(config), world_(std::move(world)), seed_(seed) {
  if (!world_) throw std::invalid_argument("Lidar: no world");
  // Re-validate through the table (catches configs built in code).
  try {
    Json j = lidar_param_table().to_json(config);
    if (config.elevations_deg.empty()) j.erase("elevations_deg");
    config_ = lidar_param_table().parse(j);
  } catch (const ParamError& e) {
    throw std::invalid_argument(std::string("Lidar: invalid config: ") + e.what());
  }
  threads_ = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
  const std::vector<double> el = config_.elevations();
  const int cols = config_.azimuth_steps, ch = int(el.size());
  dirs_.resize(size_t(cols) * size_t(ch));
  for (int i = 0; i < cols; ++i) {
    const double az = 2.0 * M_PI * i / cols;
    for (int k = 0; k < ch; ++k) {
      const double e = el[size_t(k)] * kDeg;
      dirs_[size_t(i) * ch + k] =
          Eigen::Vector3d(std::cos(e) * std::cos(az), std::cos(e) * std::sin(az), std::sin(e));
    }
  }
}

Lidar::~Lidar() = default;

Scan Lidar::scan(double t_start, const std::function<Eigen::Isometry3d(double t)>& body_pose_at) {
  Scan s;
  scan_into(s, t_start, body_pose_at);
  return s;
}

void Lidar::scan_into(Scan& out, double t_start,
                      const std::function<Eigen::Isometry3d(double t)>& body_pose_at) {
  const int cols = config_.azimuth_steps;
  const int ch = int(dirs_.size() / size_t(cols));
  const size_t rays = dirs_.size();
  const double dt = period() / cols;
  const double max_range = config_.max_range_m;
  const Eigen::Isometry3d mount = config_.mount();
  const uint64_t index = next_index_++;

  poses_.resize(size_t(cols));
  for (int i = 0; i < cols; ++i) poses_[size_t(i)] = body_pose_at(t_start + i * dt) * mount;
  range_.assign(rays, 0.0);
  status_.assign(rays, uint8_t(RayStatus::NoReturn));

  // Cast: columns in chunks claimed from an atomic counter; every ray writes only its own slot,
  // and its random numbers depend only on (seed, scan, ray), so the result is thread-count free.
  const RayMethod method = method_;
  const World& world = *world_;
  const double noise = config_.range_noise_std_m, dropout = config_.dropout;
  const double min_range = config_.min_range_m;
  const uint64_t seed = seed_;
  constexpr int kChunk = 8;
  std::atomic<int> next{0};
  auto work = [&] {
    for (;;) {
      const int c0 = next.fetch_add(kChunk, std::memory_order_relaxed);
      if (c0 >= cols) return;
      const int c1 = std::min(cols, c0 + kChunk);
      for (int c = c0; c < c1; ++c) {
        const Eigen::Isometry3d& T = poses_[size_t(c)];
        const Eigen::Vector3d o = T.translation();
        for (int k = 0; k < ch; ++k) {
          const size_t r = size_t(c) * ch + k;
          if (dropout > 0 && unit_open(lidar_hash(seed, index, r, 0)) < dropout) {
            status_[r] = uint8_t(RayStatus::Dropout);
            continue;
          }
          RayHit hit;
          if (!world.raycast_with(method, o, T.linear() * dirs_[r], max_range, &hit)) {
            status_[r] = uint8_t(RayStatus::NoReturn);
            continue;
          }
          double range = hit.range;
          if (noise > 0) {
            // Box-Muller on two counter-based uniforms.
            const double u1 = unit_open(lidar_hash(seed, index, r, 1));
            const double u2 = unit_open(lidar_hash(seed, index, r, 2));
            range += noise * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
          }
          range_[r] = range;
          status_[r] = uint8_t(range < min_range ? RayStatus::TooNear : RayStatus::Hit);
        }
      }
    }
  };
  const int nthreads = method == RayMethod::CollisionWorld ? 1 : std::min(threads_, cols);
  if (nthreads <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(size_t(nthreads - 1));
    for (int i = 1; i < nthreads; ++i) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();
  }

  // Gather in ray order.
  out.index = index;
  out.t_start = t_start;
  out.t_end = t_start + period();
  out.max_range_m = max_range;
  out.channels = ch;
  out.columns = cols;
  out.rays = rays;
  out.status = status_;
  size_t hits = 0, misses = 0;
  for (uint8_t st : status_) {
    hits += st == uint8_t(RayStatus::Hit);
    misses += st == uint8_t(RayStatus::NoReturn);
  }
  for (auto* v : {&out.points_world, &out.points_sensor, &out.origins}) v->resize(3 * hits);
  out.times.resize(hits);
  out.ranges.resize(hits);
  out.point_ray.resize(hits);
  out.miss_dirs.resize(3 * misses);
  out.miss_origins.resize(3 * misses);
  out.miss_times.resize(misses);
  size_t n = 0, m = 0;
  for (int c = 0; c < cols; ++c) {
    const Eigen::Isometry3d& T = poses_[size_t(c)];
    const Eigen::Vector3d o = T.translation();
    const double t = t_start + c * dt;
    for (int k = 0; k < ch; ++k) {
      const size_t r = size_t(c) * ch + k;
      if (status_[r] == uint8_t(RayStatus::Hit)) {
        const Eigen::Vector3d ps = dirs_[r] * range_[r];
        const Eigen::Vector3d pw = T * ps;
        for (int a = 0; a < 3; ++a) {
          out.points_world[3 * n + a] = pw[a];
          out.points_sensor[3 * n + a] = ps[a];
          out.origins[3 * n + a] = o[a];
        }
        out.times[n] = t;
        out.ranges[n] = range_[r];
        out.point_ray[n] = uint32_t(r);
        ++n;
      } else if (status_[r] == uint8_t(RayStatus::NoReturn)) {
        const Eigen::Vector3d d = T.linear() * dirs_[r];
        for (int a = 0; a < 3; ++a) {
          out.miss_dirs[3 * m + a] = d[a];
          out.miss_origins[3 * m + a] = o[a];
        }
        out.miss_times[m] = t;
        ++m;
      }
    }
  }
}

}  // namespace cavern
