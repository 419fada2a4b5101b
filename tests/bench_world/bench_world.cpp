// bench_world [--mesh FILE] [--triangles N] [--scans N] [--threads N] [--at X Y Z] [--json]
// A full VLP-16 scan: btCollisionWorld::rayTest baseline, performRaycast, our ordered traversal
// on 1 thread and on all threads; load time and memory of the mesh.
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "world/bench_lidar.hpp"
#include "world/monitor.hpp"
#include "world/synthetic.hpp"
#include "world/world.hpp"

namespace {
// Flies 10 s at 5 m/s along the synthetic tube (1 ms physics steps) with a wobble towards the
// walls; prints the monitor's cost per step and how many full FCL queries it paid.
int bench_monitor(size_t triangles) {
  namespace syn = cavern::synthetic;
  const double length = 400;
  const auto m = syn::noisy_tube(triangles, length, 1.5, 7);
  auto w = cavern::World::from_triangles(m.vertices, m.indices, "tube");
  w->stats();  // wait for FCL
  cavern::Monitor mon(w, 0.25);
  const double dt = 0.001, v = 5;
  auto pos = [&](double t) {
    const double s = 0.1 + v * t / length;
    return Eigen::Vector3d(syn::noisy_tube_centre(length, s) +
                           Eigen::Vector3d(0, 0, 0.9 * std::sin(2.0 * t)));
  };
  Eigen::Vector3d prev = pos(0);
  const auto t0 = std::chrono::steady_clock::now();
  const int steps = 10000;
  for (int i = 1; i <= steps; ++i) {
    const Eigen::Vector3d p = pos(i * dt);
    mon.step(i * dt, prev, p, 6);
    prev = p;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& st = mon.stats();
  std::cout << "monitor: " << triangles << " triangles, " << steps << " steps in " << s << " s ("
            << 1e6 * s / steps << " us a step); skipped " << st.skipped << ", cache builds "
            << st.cache_builds << ", full FCL distances " << st.fcl_distance << ", point queries "
            << st.point_queries << ", swept checks " << st.segment_queries << "; min clearance "
            << mon.min_clearance() << " m, collisions " << mon.collisions() << "\n";
  const auto t1 = std::chrono::steady_clock::now();
  for (int i = 0; i < 200; ++i) w->distance(pos(i * 0.05));
  const double fs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  std::cout << "  one full FCL distance: " << 1e6 * fs / 200 << " us\n";
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  cavern::BenchLidarOptions opt;
  bool json = false;
  bool monitor = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto need = [&](int k) {
      if (i + k >= argc) {
        std::cerr << a << ": missing value\n";
        std::exit(2);
      }
    };
    if (a == "--mesh")
      need(1), opt.mesh = argv[++i];
    else if (a == "--triangles")
      need(1), opt.synthetic_triangles = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--scans")
      need(1), opt.scans = std::atoi(argv[++i]);
    else if (a == "--threads")
      need(1), opt.threads = std::atoi(argv[++i]);
    else if (a == "--at") {
      need(3);
      opt.position =
          Eigen::Vector3d(std::atof(argv[i + 1]), std::atof(argv[i + 2]), std::atof(argv[i + 3]));
      i += 3;
    } else if (a == "--json") {
      json = true;
    } else if (a == "--monitor") {
      monitor = true;
    } else {
      std::cerr << "usage: bench_world [--mesh FILE] [--triangles N] [--scans N] [--threads N] "
                   "[--at X Y Z] [--json] [--monitor]\n";
      return 2;
    }
  }
  try {
    if (monitor) return bench_monitor(opt.synthetic_triangles);
    const auto r = cavern::bench_lidar(opt);
    std::cout << (json ? r.json() + "\n" : r.text());
  } catch (const std::exception& e) {
    std::cerr << "bench_world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
