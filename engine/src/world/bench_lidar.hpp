// `cavern bench lidar`: a full VLP-16 scan inside a big cave, three ways, in one run:
// the plain single-threaded btCollisionWorld::rayTest baseline, our ordered BVH traversal on one
// thread, and the same on all threads; plus load time and memory of the mesh.
#ifndef CAVERN_WORLD_BENCH_LIDAR_HPP
#define CAVERN_WORLD_BENCH_LIDAR_HPP

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

namespace cavern {

struct BenchLidarOptions {
  std::string mesh;                         // mesh file; empty = synthetic noisy tube
  size_t synthetic_triangles = 1000000;     // size of the synthetic tube
  int scans = 5;                            // scans per method
  int threads = 0;                          // 0 = all hardware threads
  std::optional<Eigen::Vector3d> position;  // sensor position; default: found inside the mesh
};

struct BenchLidarResult {
  std::string mesh;
  size_t triangles = 0;
  double load_s = 0, read_s = 0, bullet_s = 0, fcl_s = 0;
  size_t memory_bytes = 0;  // World::memory_bytes()
  size_t mesh_bytes = 0, bullet_bytes = 0, fcl_bytes = 0;
  long rss_delta_bytes = 0;  // resident set growth over the load
  Eigen::Vector3d position{0, 0, 0};
  size_t rays_per_scan = 0;
  int threads = 1;
  double baseline_rays_s = 0;         // btCollisionWorld::rayTest, 1 thread
  double perform_raycast_rays_s = 0;  // btBvhTriangleMeshShape::performRaycast, 1 thread
  double fast_1t_rays_s = 0;          // ordered traversal, 1 thread
  double fast_all_rays_s = 0;         // ordered traversal, all threads
  // The same per process CPU-second (independent of other load on a shared machine).
  double baseline_rays_cpu_s = 0, perform_raycast_rays_cpu_s = 0, fast_1t_rays_cpu_s = 0,
         fast_all_rays_cpu_s = 0;
  size_t mismatches = 0;  // rays whose hit differs from the baseline by > 1e-6 m
  double hit_fraction = 0, median_range_m = 0;
  std::string text() const;  // human-readable report
  std::string json() const;
};

BenchLidarResult bench_lidar(const BenchLidarOptions& options);

}  // namespace cavern

#endif  // CAVERN_WORLD_BENCH_LIDAR_HPP
