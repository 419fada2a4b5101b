#include "world/bench_lidar.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "world/lidar.hpp"
#include "world/synthetic.hpp"
#include "world/world.hpp"

namespace cavern {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

long rss_bytes() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return resident * sysconf(_SC_PAGESIZE);
}

// Odd number of surface crossings along +x and at least 0.5 m free in the six axis directions.
bool inside(const World& w, const Eigen::Vector3d& p) {
  const Eigen::Vector3d axes[6] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                   Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                   Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  const double far = 2 * w.bounds().diagonal().norm() + 1;
  for (const auto& a : axes) {
    RayHit h;
    if (!w.raycast(p, a, far, &h) || h.range < 0.5) return false;
  }
  int crossings = 0;
  Eigen::Vector3d o = p;
  RayHit h;
  while (crossings < 10000 && w.raycast(o, Eigen::Vector3d::UnitX(), far, &h)) {
    ++crossings;
    o += Eigen::Vector3d::UnitX() * (h.range + 1e-6);
  }
  return crossings % 2 == 1;
}

Eigen::Vector3d find_inside(const World& w) {
  const auto b = w.bounds();
  uint64_t z = 12345;
  auto next = [&z] {
    z += 0x9E3779B97F4A7C15ull;
    uint64_t x = z;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return double((x ^ (x >> 31)) >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) p[a] = b.min()[a] + next() * (b.max()[a] - b.min()[a]);
    if (inside(w, p)) return p;
  }
  throw std::runtime_error("bench lidar: found no point inside the mesh; pass a position");
}

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Wall seconds; *cpu gets the process CPU seconds over the same scans.
double time_scans(Lidar& lidar, const Eigen::Isometry3d& pose, int scans, Scan& out, double* cpu) {
  const double c0 = cpu_now();
  const auto t0 = Clock::now();
  for (int i = 0; i < scans; ++i)
    lidar.scan_into(out, i * lidar.period(), [&](double) { return pose; });
  const double wall = since(t0);
  *cpu = cpu_now() - c0;
  return wall;
}
}  // namespace

BenchLidarResult bench_lidar(const BenchLidarOptions& opt) {
  BenchLidarResult r;
  std::string path = opt.mesh;
  if (path.empty()) {
    const double length = 400;
    const auto m = synthetic::noisy_tube(opt.synthetic_triangles, length, 1.5, 7);
    path = (std::ostringstream() << "/tmp/cavern_bench_tube_" << opt.synthetic_triangles << "_"
                                 << getpid() << ".ply")
               .str();
    synthetic::write_ply_binary(m, path);
    if (!opt.position) r.position = synthetic::noisy_tube_centre(length, 0.1);
  }
  const long rss0 = rss_bytes();
  const auto t0 = Clock::now();
  World::clear_cache();
  auto world = World::load(path);
  r.load_s = since(t0);             // Bullet ready; FCL continues in the background
  const auto& st = world->stats();  // waits for FCL
  r.rss_delta_bytes = rss_bytes() - rss0;
  if (opt.mesh.empty()) std::remove(path.c_str());
  r.mesh = opt.mesh.empty() ? "synthetic noisy tube" : opt.mesh;
  r.triangles = world->triangle_count();
  r.read_s = st.read_s;
  r.bullet_s = st.bullet_s;
  r.fcl_s = st.fcl_s;
  r.memory_bytes = world->memory_bytes();
  r.mesh_bytes = st.mesh_bytes;
  r.bullet_bytes = st.bullet_bytes;
  r.fcl_bytes = st.fcl_bytes;
  if (opt.position)
    r.position = *opt.position;
  else if (!opt.mesh.empty())
    r.position = find_inside(*world);

  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = r.position;
  LidarConfig cfg;  // VLP-16
  cfg.range_noise_std_m = 0;
  const int scans = std::max(1, opt.scans);

  Lidar base(cfg, world, 1, 1);
  base.set_ray_method(RayMethod::CollisionWorld);
  Scan ref;
  base.scan_into(ref, 0, [&](double) { return pose; });  // warm-up (builds the world)
  r.rays_per_scan = ref.rays;
  const double total = double(ref.rays) * scans;
  double cpu = 0;
  r.baseline_rays_s = total / time_scans(base, pose, scans, ref, &cpu);
  r.baseline_rays_cpu_s = total / cpu;

  Lidar pr(cfg, world, 1, 1);
  pr.set_ray_method(RayMethod::PerformRaycast);
  Scan s;
  r.perform_raycast_rays_s = total / time_scans(pr, pose, scans, s, &cpu);
  r.perform_raycast_rays_cpu_s = total / cpu;

  Lidar fast1(cfg, world, 1, 1);
  r.fast_1t_rays_s = total / time_scans(fast1, pose, scans, s, &cpu);
  r.fast_1t_rays_cpu_s = total / cpu;
  Lidar fastn(cfg, world, opt.threads, 1);
  r.threads = fastn.threads();
  r.fast_all_rays_s = total / time_scans(fastn, pose, scans, s, &cpu);
  r.fast_all_rays_cpu_s = total / cpu;

  // Same hits as the baseline?
  size_t ia = 0, ib = 0;
  std::vector<double> ranges;
  for (size_t ray = 0; ray < ref.rays; ++ray) {
    const bool ha = ref.status[ray] == uint8_t(RayStatus::Hit);
    const bool hb = s.status[ray] == uint8_t(RayStatus::Hit);
    if (ha != hb) {
      ++r.mismatches;
    } else if (ha && std::fabs(ref.ranges[ia] - s.ranges[ib]) > 1e-6) {
      ++r.mismatches;
    }
    if (ha) ranges.push_back(ref.ranges[ia++]);
    if (hb) ++ib;
  }
  r.hit_fraction = double(ranges.size()) / double(ref.rays);
  if (!ranges.empty()) {
    std::nth_element(ranges.begin(), ranges.begin() + long(ranges.size() / 2), ranges.end());
    r.median_range_m = ranges[ranges.size() / 2];
  }
  return r;
}

std::string BenchLidarResult::text() const {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(3);
  o << "mesh: " << mesh << " (" << triangles << " triangles)\n"
    << "load: " << load_s << " s until rays can be cast (read " << read_s << " s, Bullet BVH "
    << bullet_s << " s); FCL BVH " << fcl_s << " s in the background\n"
    << "memory: " << double(memory_bytes) / 1048576.0 << " MiB (mesh + BVHs), RSS growth "
    << double(rss_delta_bytes) / 1048576.0 << " MiB (mesh " << double(mesh_bytes) / 1048576.0
    << ", Bullet BVH " << double(bullet_bytes) / 1048576.0 << ", FCL "
    << double(fcl_bytes) / 1048576.0 << " MiB)\n"
    << "sensor at (" << position.x() << ", " << position.y() << ", " << position.z() << "), "
    << rays_per_scan << " rays a scan, " << 100 * hit_fraction << "% hits, median range "
    << median_range_m << " m\n";
  o.precision(0);
  auto line = [&](const char* name, double v) {
    o << "  " << name << v << " rays/s (";
    o.precision(2);
    o << (v / baseline_rays_s) << "x baseline, " << 1000.0 * double(rays_per_scan) / v
      << " ms a scan)\n";
    o.precision(0);
  };
  o << "rays:\n";
  o << "  btCollisionWorld::rayTest, 1 thread (baseline): " << baseline_rays_s << " rays/s\n";
  line("performRaycast, 1 thread:                       ", perform_raycast_rays_s);
  line("ordered BVH traversal, 1 thread:                ", fast_1t_rays_s);
  o << "  ordered BVH traversal, " << threads << " threads:";
  line("               ", fast_all_rays_s);
  o << "rays per CPU-second (load-independent): baseline " << baseline_rays_cpu_s
    << ", performRaycast " << perform_raycast_rays_cpu_s << ", ordered 1 thread "
    << fast_1t_rays_cpu_s << ", ordered " << threads << " threads " << fast_all_rays_cpu_s << "\n";
  o << "mismatches vs baseline: " << mismatches << " rays\n";
  return o.str();
}

std::string BenchLidarResult::json() const {
  nlohmann::json j{{"mesh", mesh},
                   {"triangles", triangles},
                   {"load_s", load_s},
                   {"read_s", read_s},
                   {"bullet_s", bullet_s},
                   {"fcl_s", fcl_s},
                   {"memory_bytes", memory_bytes},
                   {"rss_delta_bytes", rss_delta_bytes},
                   {"rays_per_scan", rays_per_scan},
                   {"threads", threads},
                   {"baseline_rays_s", baseline_rays_s},
                   {"perform_raycast_rays_s", perform_raycast_rays_s},
                   {"fast_1t_rays_s", fast_1t_rays_s},
                   {"fast_all_rays_s", fast_all_rays_s},
                   {"baseline_rays_cpu_s", baseline_rays_cpu_s},
                   {"perform_raycast_rays_cpu_s", perform_raycast_rays_cpu_s},
                   {"fast_1t_rays_cpu_s", fast_1t_rays_cpu_s},
                   {"fast_all_rays_cpu_s", fast_all_rays_cpu_s},
                   {"speedup_all_vs_baseline", fast_all_rays_s / baseline_rays_s},
                   {"mismatches", mismatches},
                   {"hit_fraction", hit_fraction},
                   {"median_range_m", median_range_m}};
  return j.dump(2);
}

}  // namespace cavern
