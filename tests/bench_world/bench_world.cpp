// bench_world [--mesh FILE] [--triangles N] [--scans N] [--threads N] [--at X Y Z] [--json]
// A full VLP-16 scan: btCollisionWorld::rayTest baseline, performRaycast, our ordered traversal
// on 1 thread and on all threads; load time and memory of the mesh.
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "world/bench_lidar.hpp"

int main(int argc, char** argv) {
  cavern::BenchLidarOptions opt;
  bool json = false;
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
    } else if (a == "--json")
      json = true;
    else {
      std::cerr << "usage: bench_world [--mesh FILE] [--triangles N] [--scans N] [--threads N] "
                   "[--at X Y Z] [--json]\n";
      return 2;
    }
  }
  try {
    const auto r = cavern::bench_lidar(opt);
    std::cout << (json ? r.json() + "\n" : r.text());
  } catch (const std::exception& e) {
    std::cerr << "bench_world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
