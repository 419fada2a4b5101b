// Synthetic worlds for the exploration tests: free space is a union of axis-aligned boxes
// (a room, an L-corridor), rays are cast analytically, and VLP-16-like scans are made from
// a position (returns and misses in the cavern_scan layout).
#ifndef CAVERN_TESTS_EXPLORATION_SYNTHETIC_WORLD_HPP
#define CAVERN_TESTS_EXPLORATION_SYNTHETIC_WORLD_HPP

#include <cavern/plugin_abi.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore::test {

struct Box {
  Vec3 lo, hi;
  bool contains(const Vec3& p, double eps = 0) const {
    for (int a = 0; a < 3; ++a)
      if (p[a] < lo[a] + eps || p[a] > hi[a] - eps) return false;
    return true;
  }
  // Distance along unit d from p (inside) to the box boundary.
  double exit(const Vec3& p, const Vec3& d) const {
    double t = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (d[a] > 1e-12) t = std::min(t, (hi[a] - p[a]) / d[a]);
      if (d[a] < -1e-12) t = std::min(t, (lo[a] - p[a]) / d[a]);
    }
    return std::max(t, 0.0);
  }
};

struct World {
  std::vector<Box> free;  // free space = union of these boxes
  bool inside(const Vec3& p, double eps = 0) const {
    for (const auto& b : free)
      if (b.contains(p, eps)) return true;
    return false;
  }
  // Distance from p to the nearest wall (only exact for points inside one box, enough here).
  double clearance(const Vec3& p) const {
    double best = 0;
    for (const auto& b : free) {
      if (!b.contains(p)) continue;
      double c = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) c = std::min({c, p[a] - b.lo[a], b.hi[a] - p[a]});
      // faces shared with another box are not walls: approximate by sampling outward
      best = std::max(best, c);
    }
    return best;
  }
  // Range to the first wall along unit d from o (inside), +inf beyond max_range.
  double cast(const Vec3& o, const Vec3& d, double max_range) const {
    double t = 0;
    for (int it = 0; it < 16; ++it) {
      const Vec3 p = o + (t + 1e-7) * d;
      double best = -1;
      for (const auto& b : free)
        if (b.contains(p)) best = std::max(best, t + 1e-7 + b.exit(p, d));
      if (best < 0) return t;
      t = best;
      if (t > max_range) return std::numeric_limits<double>::infinity();
    }
    return t;
  }
};

inline World box_room(Vec3 lo, Vec3 hi) { return World{{Box{lo, hi}}}; }

// An L: a corridor along x, then one along y.
inline World l_corridor() {
  return World{{Box{{0, 0, 0}, {12, 3, 3}}, Box{{9, 0, 0}, {12, 10, 3}}}};
}

// A square ring of 3 m wide corridors round a 10 m x 10 m block: 16 m x 16 m x 3 m outside.
inline World square_ring() {
  return World{{Box{{0, 0, 0}, {16, 3, 3}}, Box{{13, 0, 0}, {16, 16, 3}},
                Box{{0, 13, 0}, {16, 16, 3}}, Box{{0, 0, 0}, {3, 16, 3}}}};
}

// A comb: a corridor 3 m wide along x (0-34 m) with dead-end spurs 2 m wide and 6 m long
// off it, alternately to +y and -y at x = 5, 12, 19 and 26 m.
inline World comb() {
  World w{{Box{{0, 0, 0}, {34, 3, 3}}}};
  for (int i = 0; i < 4; ++i) {
    const double x = 5 + 7 * i;
    w.free.push_back(i % 2 == 0 ? Box{{x, 3, 0}, {x + 2, 9, 3}} : Box{{x, -6, 0}, {x + 2, 0, 3}});
  }
  return w;
}

// Points, origins and misses of one scan; `scan()` views them as a cavern_scan.
struct SyntheticScan {
  std::vector<double> points, origins, times, miss_dirs, miss_origins;
  double max_range = 30;
  cavern_scan scan() const {
    cavern_scan s{};
    s.count = points.size() / 3;
    s.points = points.data();
    s.origins = origins.data();
    s.times = times.data();
    s.max_range_m = max_range;
    s.miss_count = miss_dirs.size() / 3;
    s.miss_dirs = miss_dirs.data();
    s.miss_origins = miss_origins.data();
    return s;
  }
};

// 16 channels over [-15, 15] degrees, `azimuth_steps` per revolution, from a fixed origin
// (or moving from o0 to o1 over the revolution).
inline SyntheticScan make_scan(const World& w, const Vec3& o0, const Vec3& o1, int azimuth_steps,
                               double max_range = 30, int channels = 16, double fov_deg = 15) {
  SyntheticScan s;
  s.max_range = max_range;
  for (int a = 0; a < azimuth_steps; ++a) {
    const double f = static_cast<double>(a) / azimuth_steps;
    const Vec3 o = (1 - f) * o0 + f * o1;
    const double az = 2 * M_PI * f;
    for (int c = 0; c < channels; ++c) {
      const double el = (-fov_deg + 2 * fov_deg * c / (channels - 1)) * M_PI / 180;
      const Vec3 d{std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
      const double r = w.cast(o, d, max_range);
      if (std::isfinite(r)) {
        const Vec3 p = o + r * d;
        s.points.insert(s.points.end(), {p[0], p[1], p[2]});
        s.origins.insert(s.origins.end(), {o[0], o[1], o[2]});
        s.times.push_back(0.1 * f);
      } else {
        s.miss_dirs.insert(s.miss_dirs.end(), {d[0], d[1], d[2]});
        s.miss_origins.insert(s.miss_origins.end(), {o[0], o[1], o[2]});
      }
    }
  }
  return s;
}

// Centres of the grid cells (res) inside the free space at least r from every wall of the
// box they are in (the ground-truth free grid of DESIGN.md's coverage metric).
inline std::vector<Vec3> free_grid(const World& w, double res, double r) {
  Vec3 lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  for (const auto& b : w.free)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], b.lo[a]);
      hi[a] = std::max(hi[a], b.hi[a]);
    }
  std::vector<Vec3> out;
  for (double x = std::floor(lo[0] / res) * res + res / 2; x < hi[0]; x += res)
    for (double y = std::floor(lo[1] / res) * res + res / 2; y < hi[1]; y += res)
      for (double z = std::floor(lo[2] / res) * res + res / 2; z < hi[2]; z += res) {
        const Vec3 p{x, y, z};
        bool ok = false;
        for (const auto& b : w.free) {
          Box sh{b.lo + Vec3{r, r, r}, b.hi - Vec3{r, r, r}};
          if (sh.contains(p)) ok = true;
        }
        if (ok) out.push_back(p);
      }
  return out;
}

}  // namespace cavern::explore::test

#endif
