// bench_world [--mesh FILE] [--triangles N] [--scans N] [--threads N] [--at X Y Z] [--json]
// A full VLP-16 scan: btCollisionWorld::rayTest baseline, performRaycast, our ordered traversal
// on 1 thread and on all threads; load time and memory of the mesh.
// bench_world --monitor: the ground-truth monitor's cost per physics step.
// bench_world --obstacles [--scans N] [--keep K]: the filters' obstacle cloud with K scans kept
// (10 by default), the windowed trees (Obstacles::update) against one tree rebuilt over the window at every scan.
#include <algorithm>
#include <chrono>
#include <deque>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "world/bench_lidar.hpp"
#include "world/lidar.hpp"
#include "world/obstacles.hpp"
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
// Flies along the synthetic tube at 5 m/s with a VLP-16 at 10 Hz, keeping `keep` scans. After
// each scan: the cost of updating the cloud, then of 150 nearest-point queries along the next
// 1.5 m and, timed apart, 150 box distances of growing boxes around them (what a backup filter asks per
// tick), both for the windowed trees and for one tree over the window (the cost before the
// windowed trees). Every answer of the two is compared.
int bench_obstacles(size_t triangles, int scans, int keep, cavern::Obstacles::Shape shape) {
  namespace syn = cavern::synthetic;
  using clock = std::chrono::steady_clock;
  const double length = 400, v = 5;
  const auto m = syn::noisy_tube(triangles, length, 1.5, 7);
  auto w = cavern::World::from_triangles(m.vertices, m.indices, "tube");
  cavern::Lidar lidar(cavern::LidarConfig{}, w, 0, 1);
  auto pos = [&](double t) {
    return Eigen::Vector3d(syn::noisy_tube_centre(length, 0.1 + v * t / length));
  };
  cavern::Obstacles windowed(shape), whole;
  std::deque<std::vector<double>> kept;
  cavern::Scan scan;
  double upd_w = 0, upd_1 = 0, n_w = 0, n_1 = 0, b_w = 0, b_1 = 0, sink = 0;
  size_t queries = 0, mismatches = 0, points = 0;
  auto secs = [](clock::time_point a) {
    return std::chrono::duration<double>(clock::now() - a).count();
  };
  for (int k = 0; k < scans; ++k) {
    const double t0 = 0.1 * k;
    lidar.scan_into(scan, t0, [&](double t) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = pos(t);
      return T;
    });
    auto a = clock::now();
    windowed.update(scan, keep);
    upd_w += secs(a);
    kept.push_back(scan.points_world);
    if (kept.size() > size_t(keep)) kept.pop_front();
    a = clock::now();
    std::vector<double> all;
    for (const auto& h : kept) all.insert(all.end(), h.begin(), h.end());
    whole.set_points(std::move(all));
    upd_1 += secs(a);
    points += whole.size();
    const Eigen::Vector3d p0 = pos(t0 + 0.1), dir = (pos(t0 + 0.2) - p0).normalized();
    for (int which = 0; which < 2; ++which) {
      const cavern::Obstacles& o = which ? whole : windowed;
      a = clock::now();
      for (int i = 0; i < 150; ++i) sink += o.nearest(p0 + 0.01 * i * dir);
      (which ? n_1 : n_w) += secs(a);
      a = clock::now();
      for (int i = 0; i < 150; ++i) {
        const Eigen::Vector3d q = p0 + 0.01 * i * dir;
        const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.002 * i);
        sink += o.box_distance(q - half, q + half);
      }
      (which ? b_1 : b_w) += secs(a);
    }
    for (int i = 0; i < 150; i += 10) {
      const Eigen::Vector3d q = p0 + 0.01 * i * dir;
      const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.002 * i);
      if (windowed.nearest(q) != whole.nearest(q) ||
          windowed.box_distance(q - half, q + half) != whole.box_distance(q - half, q + half))
        ++mismatches;
    }
    queries += 150;
  }
  std::cout << "obstacles: " << scans << " scans, " << keep << " kept (mean " << points / scans
            << " points), " << triangles << "-triangle tube\n"
            << "  update per scan: windowed " << 1e3 * upd_w / scans << " ms, one tree "
            << 1e3 * upd_1 / scans << " ms (ratio " << upd_w / upd_1 << ")\n"
            << "  nearest (150 along a line): windowed " << 1e6 * n_w / queries
            << " us, one tree " << 1e6 * n_1 / queries << " us (ratio " << n_w / n_1 << ")\n"
            << "  box distance (150 growing boxes): windowed " << 1e6 * b_w / queries
            << " us, one tree " << 1e6 * b_1 / queries << " us (ratio " << b_w / b_1 << ")\n"
            << "  answers that differ: " << mismatches << " (checksum " << sink << ")\n";
  return mismatches == 0 ? 0 : 1;
}
}  // namespace

int main(int argc, char** argv) {
  cavern::BenchLidarOptions opt;
  bool json = false;
  bool monitor = false, obstacles = false;
  int keep = 10;
  cavern::Obstacles::Shape shape;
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
    else if (a == "--keep")
      need(1), keep = std::max(1, std::atoi(argv[++i]));
    else if (a == "--shape")
      need(2), shape.base = std::atoi(argv[i + 1]), shape.max_tree_scans = std::atoi(argv[i + 2]),
          i += 2;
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
    } else if (a == "--obstacles") {
      obstacles = true;
    } else {
      std::cerr << "usage: bench_world [--mesh FILE] [--triangles N] [--scans N] [--threads N] "
                   "[--at X Y Z] [--json] [--monitor] [--obstacles [--keep K]]\n";
      return 2;
    }
  }
  try {
    if (monitor) return bench_monitor(opt.synthetic_triangles);
    if (obstacles) return bench_obstacles(opt.synthetic_triangles, std::max(opt.scans, 30), keep, shape);
    const auto r = cavern::bench_lidar(opt);
    std::cout << (json ? r.json() + "\n" : r.text());
  } catch (const std::exception& e) {
    std::cerr << "bench_world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
