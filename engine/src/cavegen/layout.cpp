// The cave's design and its signed-distance field (negative in free space).
//
// A cave is a jittered lattice of nodes joined by wiggling tunnels: a random spanning tree
// (branches, dead ends) plus extra lattice edges (loops), some of which carry a 0.75 m
// constriction ("throat" slots). Chambers of 8-13 m sit on some nodes, narrow dead-end
// "pockets" leave tunnel walls, rocks (spheres) protrude from walls, floors and ceilings, the
// floor follows a smooth height field and the tunnel height varies along each tunnel; value
// noise on the distance roughens every surface (weakly inside slots so they stay 0.75 m).
#include "cavegen/layout.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "core/errors.hpp"

namespace cavern::cavegen::detail {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSminGroups = 0.6;  // blend radius between tunnels / chambers at junctions
constexpr double kSmaxRocks = 0.2;   // blend radius of rocks into walls
constexpr double kAmpMax = 0.3;      // largest noise amplitude (m)
constexpr double kSlotHalfWidth = 0.375;

// ---------------------------------------------------------------------------------------------
// Deterministic random numbers (no std:: distributions: their output is implementation-defined).
uint64_t splitmix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(splitmix(seed ^ 0x5CA1AB1Eull)) {}
  uint64_t next() {
    s_ += 0x9E3779B97F4A7C15ull;
    return splitmix(s_);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int below(int n) { return int(next() % uint64_t(n)); }
  template <class T>
  void shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[next() % i]);
  }

 private:
  uint64_t s_;
};

// Value noise in [-1, 1] with quintic fade (C2).
double lattice_value(int64_t x, int64_t y, int64_t z, uint64_t seed) {
  uint64_t h = seed;
  h = splitmix(h ^ uint64_t(x) * 0x8CB92BA72F3D8DD7ull);
  h = splitmix(h ^ uint64_t(y) * 0xD6E8FEB86659FD93ull);
  h = splitmix(h ^ uint64_t(z) * 0xA0761D6478BD642Full);
  return double(h >> 11) * 0x1.0p-52 - 1.0;
}
double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }
double lerp(double a, double b, double t) { return a + (b - a) * t; }

double value_noise(double x, double y, double z, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = int64_t(fx), iy = int64_t(fy), iz = int64_t(fz);
  const double u = fade(x - fx), v = fade(y - fy), w = fade(z - fz);
  double c[2][2];
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      c[dz][dy] = lerp(lattice_value(ix, iy + dy, iz + dz, seed),
                       lattice_value(ix + 1, iy + dy, iz + dz, seed), u);
  return lerp(lerp(c[0][0], c[0][1], v), lerp(c[1][0], c[1][1], v), w);
}

// Rock roughness: 3 octaves, wavelengths 4, 2, 1 m, in [-1, 1].
double rough(double x, double y, double z, uint64_t seed) {
  double s = value_noise(x * 0.25, y * 0.25, z * 0.25, seed);
  s += 0.5 * value_noise(x * 0.5 + 17.3, y * 0.5 + 5.1, z * 0.5 + 9.7, seed + 1);
  s += 0.25 * value_noise(x + 3.7, y + 11.9, z + 23.3, seed + 2);
  return s / 1.75;
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Noise amplitude from the local half width: weak in slots, up to kAmpMax in wide tunnels.
double amp_of(double hw) { return std::min(kAmpMax, 0.03 + 0.25 * std::max(0.0, hw - 0.5)); }

// ---------------------------------------------------------------------------------------------
// Primitive distances.

inline void seg_eval(const Seg& s, double px, double py, double pz, double& d, double& hw) {
  const double dx = s.bx - s.ax, dy = s.by - s.ay;
  double t = ((px - s.ax) * dx + (py - s.ay) * dy) * s.inv_len2;
  t = std::clamp(t, 0.0, 1.0);
  const double cx = s.ax + t * dx, cy = s.ay + t * dy;
  hw = s.wa + t * (s.wb - s.wa);
  const double fl = s.fa + t * (s.fb - s.fa);
  const double hh = 0.5 * (s.ha + t * (s.hb - s.ha));
  const double rc = std::min(s.rc_abs, s.rc_frac * std::min(hw, hh));
  const double qx = std::hypot(px - cx, py - cy) - hw + rc;
  const double qz = std::abs(pz - fl - hh) - hh + rc;
  d = std::hypot(std::max(qx, 0.0), std::max(qz, 0.0)) + std::min(std::max(qx, qz), 0.0) - rc;
}

double box_eval(const Box& b, double px, double py, double pz) {
  const double q[3] = {std::abs(px - 0.5 * (b.lo[0] + b.hi[0])) - 0.5 * (b.hi[0] - b.lo[0]),
                       std::abs(py - 0.5 * (b.lo[1] + b.hi[1])) - 0.5 * (b.hi[1] - b.lo[1]),
                       std::abs(pz - 0.5 * (b.lo[2] + b.hi[2])) - 0.5 * (b.hi[2] - b.lo[2])};
  const double out = std::hypot(std::max(q[0], 0.0), std::max(q[1], 0.0), std::max(q[2], 0.0));
  return out + std::min(std::max({q[0], q[1], q[2]}), 0.0);
}

// smin of (a, amp_a) and (b, amp_b); the amplitude is blended with the same weight.
inline void smin(double& a, double& amp_a, double b, double amp_b, double k) {
  const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  a = b + (a - b) * h - k * h * (1 - h);
  amp_a = amp_b + (amp_a - amp_b) * h;
}

constexpr uint32_t kRockBit = 0x80000000u;

// The field at p from a sorted candidate list (segment ids, then rock ids | kRockBit).
// Returns the distance before noise; amp receives the noise amplitude.
double eval_candidates(const Layout& L, const uint32_t* items, size_t n, double px, double py,
                       double pz, double& amp) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  double total = inf, tamp = 0;
  int group = -1;
  double gd = inf, ghw = 0;
  size_t i = 0;
  for (; i < n && !(items[i] & kRockBit); ++i) {
    const Seg& s = L.segs[items[i]];
    if (s.group != group) {
      if (group >= 0) {
        if (total == inf) {
          total = gd;
          tamp = amp_of(ghw);
        } else {
          smin(total, tamp, gd, amp_of(ghw), kSminGroups);
        }
      }
      group = s.group;
      gd = inf;
    }
    double d, hw;
    seg_eval(s, px, py, pz, d, hw);
    if (d < gd) {
      gd = d;
      ghw = hw;
    }
  }
  if (group >= 0) {
    if (total == inf) {
      total = gd;
      tamp = amp_of(ghw);
    } else {
      smin(total, tamp, gd, amp_of(ghw), kSminGroups);
    }
  }
  if (total == inf) {
    amp = 0;
    return 1e9;
  }
  for (; i < n; ++i) {
    const Rock& r = L.rocks[items[i] & ~kRockBit];
    const double dr =
        std::sqrt((px - r.x) * (px - r.x) + (py - r.y) * (py - r.y) + (pz - r.z) * (pz - r.z)) -
        r.r;
    // smax(total, -dr) = -smin(-total, dr)
    double a = -total, dummy = 0;
    smin(a, dummy, dr, 0.0, kSmaxRocks);
    total = -a;
  }
  amp = tamp * L.noise_scale;
  return total;
}

double eval_full(const Layout& L, const uint32_t* items, size_t n, double px, double py,
                 double pz) {
  if (!L.boxes.empty()) {
    double d = 1e9;
    for (const Box& b : L.boxes) d = std::min(d, box_eval(b, px, py, pz));
    return d;
  }
  double amp;
  double d = eval_candidates(L, items, n, px, py, pz, amp);
  if (amp > 0) d += amp * rough(px, py, pz, L.seed * 7919 + 13);
  return d;
}

// ---------------------------------------------------------------------------------------------
// Presets.

struct CaveParams {
  double sx, sy;  // footprint
  int cols, rows;
  double margin;
  int loops, throats, pockets, chambers;
  double chamber_r_lo, chamber_r_hi;
  double floor_amp;
  double voxel, adaptivity, free_voxel;
  double rock_lo, rock_hi, rock_node_gap;  // rock spacing along tunnels, keep-out at junctions
};

CaveParams cave_params(const std::string& preset) {
  if (preset == "paper")
    return {240, 460, 7, 13, 12.0, 16, 6, 18, 10, 4.4, 6.5, 1.5, 0.25, 0.3, 0.5, 5.0, 10.0, 5.0};
  return {60, 40, 5, 3, 5.0, 3, 1, 3, 1, 4.5, 4.8, 0.7, 0.25, 0.3, 0.25, 2.5, 5.0, 3.0};
}

struct Node {
  double x, y, hw, h;
};

double floor_field(double x, double y, double amp, uint64_t seed) {
  double s = value_noise(x / 70.0, y / 70.0, 0.5, seed + 101);
  s += 0.4 * value_noise(x / 25.0 + 7.1, y / 25.0 + 3.3, 0.5, seed + 102);
  return amp * s / 1.4;
}

void add_seg(Layout& L, const Vec3& a, const Vec3& b, double ha, double hb, double wa, double wb,
             double rc_abs, double rc_frac, int group) {
  Seg s{a[0], a[1], b[0], b[1], a[2], b[2], ha, hb, wa, wb, rc_abs, rc_frac, 0.0, group};
  const double l2 = (b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]);
  s.inv_len2 = l2 > 1e-12 ? 1.0 / l2 : 0.0;
  L.segs.push_back(s);
}

// Sample points of a tunnel: position (x, y, floor), half width, height.
struct Sample {
  double x, y, f, hw, h, s;  // s = arc length from the start
  double u = 0;              // t * straight length: the parameter of the throat profile
};

double dist_to_other_groups(const Layout& L, const Vec3& p, int skip_group) {
  double best = 1e9;
  for (const Seg& s : L.segs) {
    if (s.group == skip_group) continue;
    double d, hw;
    seg_eval(s, p[0], p[1], p[2], d, hw);
    best = std::min(best, d);
  }
  return best;
}

Layout make_cave(const std::string& preset, uint64_t seed) {
  const CaveParams P = cave_params(preset);
  Layout L;
  L.preset = preset;
  L.seed = seed;
  L.is_cave = true;
  L.voxel = P.voxel;
  L.adaptivity = P.adaptivity;
  L.free_voxel = P.free_voxel;
  L.noise_scale = 1.0;
  L.fp_min = {0, 0};
  L.fp_max = {P.sx, P.sy};
  Rng rng(seed * 0x100000001B3ull + (preset == "paper" ? 1 : 2));
  const uint64_t fseed = seed * 31 + 7;

  // Lattice nodes.
  const double dx = (P.sx - 2 * P.margin) / (P.cols - 1);
  const double dy = (P.sy - 2 * P.margin) / (P.rows - 1);
  std::vector<Node> nodes(size_t(P.cols) * P.rows);
  for (int r = 0; r < P.rows; ++r)
    for (int c = 0; c < P.cols; ++c) {
      Node& n = nodes[size_t(c + P.cols * r)];
      n.x =
          std::clamp(P.margin + c * dx + rng.uniform(-0.22, 0.22) * dx, P.margin, P.sx - P.margin);
      n.y =
          std::clamp(P.margin + r * dy + rng.uniform(-0.22, 0.22) * dy, P.margin, P.sy - P.margin);
      n.hw = rng.uniform(0.9, 1.7);
      n.h = rng.uniform(2.7, 3.3);
    }
  auto id = [&](int c, int r) { return c + P.cols * r; };

  // Lattice edges, random spanning tree (Kruskal), then loops and throats.
  std::vector<std::pair<int, int>> edges;
  for (int r = 0; r < P.rows; ++r)
    for (int c = 0; c < P.cols; ++c) {
      if (c + 1 < P.cols) edges.emplace_back(id(c, r), id(c + 1, r));
      if (r + 1 < P.rows) edges.emplace_back(id(c, r), id(c, r + 1));
    }
  rng.shuffle(edges);
  std::vector<int> parent(nodes.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
    return x;
  };
  std::vector<std::pair<int, int>> tree, rest;
  for (auto e : edges) {
    const int a = find(e.first), b = find(e.second);
    if (a != b) {
      parent[size_t(a)] = b;
      tree.push_back(e);
    } else {
      rest.push_back(e);
    }
  }
  struct Edge {
    int a, b;
    bool throat;
  };
  std::vector<Edge> open;
  for (auto e : tree) open.push_back({e.first, e.second, false});
  size_t used = 0;
  for (; used < rest.size() && int(used) < P.loops; ++used)
    open.push_back({rest[used].first, rest[used].second, false});
  L.loops = used;
  for (int t = 0; used < rest.size() && t < P.throats; ++used, ++t)
    open.push_back({rest[used].first, rest[used].second, true});

  // Entrance and exit at the two ends of the long axis.
  const bool long_x = P.sx >= P.sy;
  const int ent_node = long_x ? id(0, P.rows / 2) : id(P.cols / 2, 0);
  const int exit_node = long_x ? id(P.cols - 1, P.rows / 2) : id(P.cols / 2, P.rows - 1);
  const double end_gap = 3.0;
  const Node& en = nodes[size_t(ent_node)];
  const Node& xn = nodes[size_t(exit_node)];
  const std::array<double, 2> ent_pt =
      long_x ? std::array<double, 2>{end_gap, en.y} : std::array<double, 2>{en.x, end_gap};
  const std::array<double, 2> exit_pt = long_x ? std::array<double, 2>{P.sx - end_gap, xn.y}
                                               : std::array<double, 2>{xn.x, P.sy - end_gap};

  std::vector<int> degree(nodes.size(), 0);
  for (const Edge& e : open) {
    ++degree[size_t(e.a)];
    ++degree[size_t(e.b)];
  }

  // Chambers on inner nodes (not the entrance/exit nodes).
  std::vector<int> chamber_nodes;
  {
    std::vector<int> cand;
    for (int n = 0; n < int(nodes.size()); ++n)
      if (n != ent_node && n != exit_node && degree[size_t(n)] >= 2) cand.push_back(n);
    rng.shuffle(cand);
    for (int n : cand) {
      if (int(chamber_nodes.size()) >= P.chambers) break;
      const Node& nd = nodes[size_t(n)];
      const double R = rng.uniform(P.chamber_r_lo, P.chamber_r_hi);
      const double half = rng.uniform(0.0, 3.0);
      const double edge_dist = std::min(
          {nd.x - L.fp_min[0], L.fp_max[0] - nd.x, nd.y - L.fp_min[1], L.fp_max[1] - nd.y});
      if (edge_dist < R + half + 1.2) continue;
      bool near = false;
      for (int m : chamber_nodes)
        near |= std::hypot(nodes[size_t(m)].x - nd.x, nodes[size_t(m)].y - nd.y) < 25;
      if (near) continue;
      chamber_nodes.push_back(n);
      const double th = rng.uniform(0, kPi);
      const double f = floor_field(nd.x, nd.y, P.floor_amp, fseed) - 0.2;
      const double H = rng.uniform(3.8, 5.0);
      const int g = int(L.segs.empty() ? 0 : L.segs.back().group + 1);
      add_seg(L, {nd.x - half * std::cos(th), nd.y - half * std::sin(th), f},
              {nd.x + half * std::cos(th), nd.y + half * std::sin(th), f}, H, H, R, R, 1.5, 0.9, g);
      L.chambers.push_back({{nd.x, nd.y, f + 0.5 * H}, 2 * R});
    }
  }

  // Tunnels. Each edge is one group; the entrance and exit tunnels are two more edges.
  struct Tunnel {
    std::vector<Sample> samples;
    int group;
    bool throat;
    double throat_s0 = 0, throat_half = 0;
    int na = -1, nb = -1;
  };
  std::vector<Tunnel> tunnels;
  auto build_tunnel = [&](double ax, double ay, double wa, double ha, double bx, double by,
                          double wb, double hb, bool throat, double wiggle) {
    Tunnel T;
    T.group = int(L.segs.empty() ? 0 : L.segs.back().group + 1);
    T.throat = throat;
    const double len = std::hypot(bx - ax, by - ay);
    const double ux = (bx - ax) / len, uy = (by - ay) / len;
    const double w1 = rng.uniform(-0.08, 0.08) * wiggle, w2 = rng.uniform(-0.05, 0.05) * wiggle,
                 w3 = rng.uniform(-0.03, 0.03) * wiggle;
    const double dw = rng.uniform(0.0, 0.5), fw = rng.uniform(1.0, 3.0),
                 pw = rng.uniform(0, 2 * kPi);
    const double dh = rng.uniform(0.0, 0.35), fh = rng.uniform(1.0, 3.0),
                 ph = rng.uniform(0, 2 * kPi);
    const double step = throat ? 0.4 : 1.0;
    const int n = std::max(2, int(std::ceil(len / step)));
    T.throat_s0 = len * rng.uniform(0.4, 0.6);
    T.throat_half = rng.uniform(1.0, 1.5);
    const double funnel = 2.5;
    double s = 0, px = ax, py = ay;
    for (int i = 0; i <= n; ++i) {
      const double t = double(i) / n;
      const double off =
          len * (w1 * std::sin(kPi * t) + w2 * std::sin(2 * kPi * t) + w3 * std::sin(3 * kPi * t));
      const double x = ax + ux * len * t - uy * off, y = ay + uy * len * t + ux * off;
      if (i > 0) s += std::hypot(x - px, y - py);
      px = x;
      py = y;
      double hw = lerp(wa, wb, t) + std::sin(kPi * t) * dw * std::sin(2 * kPi * fw * t + pw);
      hw = std::max(hw, 0.85);
      double h = lerp(ha, hb, t) + std::sin(kPi * t) * dh * std::sin(2 * kPi * fh * t + ph);
      h = std::clamp(h, 2.4, 3.7);
      if (throat) {
        const double u = std::abs(t * len - T.throat_s0);  // arc length ~ t*len for the profile
        if (u <= T.throat_half)
          hw = kSlotHalfWidth;
        else if (u <= T.throat_half + funnel)
          hw = lerp(kSlotHalfWidth, hw, smoothstep((u - T.throat_half) / funnel));
      }
      T.samples.push_back({x, y, floor_field(x, y, P.floor_amp, fseed), hw, h, s, t * len});
    }
    for (size_t i = 0; i + 1 < T.samples.size(); ++i) {
      const Sample& p = T.samples[i];
      const Sample& q = T.samples[i + 1];
      add_seg(L, {p.x, p.y, p.f}, {q.x, q.y, q.f}, p.h, q.h, p.hw, q.hw, 1e9, 0.6, T.group);
      L.tunnel_length += std::hypot(std::hypot(q.x - p.x, q.y - p.y), q.f - p.f);
    }
    return T;
  };
  for (const Edge& e : open) {
    const Node& a = nodes[size_t(e.a)];
    const Node& b = nodes[size_t(e.b)];
    Tunnel T = build_tunnel(a.x, a.y, a.hw, a.h, b.x, b.y, b.hw, b.h, e.throat, 1.0);
    T.na = e.a;
    T.nb = e.b;
    if (e.throat) {
      // The narrow part: samples within throat_half of s0 (by the profile parameter).
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      const size_t n = T.samples.size() - 1;
      auto at = [&](double s_) {
        const double tt = std::clamp(s_ / len, 0.0, 1.0) * double(n);
        const size_t i = std::min(n - 1, size_t(tt));
        const double fr = tt - double(i);
        const Sample& p = T.samples[i];
        const Sample& q = T.samples[i + 1];
        return Sample{lerp(p.x, q.x, fr),
                      lerp(p.y, q.y, fr),
                      lerp(p.f, q.f, fr),
                      lerp(p.hw, q.hw, fr),
                      lerp(p.h, q.h, fr),
                      0,
                      s_};
      };
      const Sample sa = at(T.throat_s0 - T.throat_half + 0.2);
      const Sample sb = at(T.throat_s0 + T.throat_half - 0.2);
      L.slots.push_back({"throat",
                         {sa.x, sa.y, sa.f + 0.5 * sa.h},
                         {sb.x, sb.y, sb.f + 0.5 * sb.h},
                         2 * kSlotHalfWidth,
                         0.5 * (sa.f + sb.f),
                         0.5 * (sa.h + sb.h)});
    }
    tunnels.push_back(std::move(T));
  }
  const Tunnel ent =
      build_tunnel(ent_pt[0], ent_pt[1], 1.2, 3.0, en.x, en.y, en.hw, en.h, false, 0.5);
  const Tunnel ext =
      build_tunnel(xn.x, xn.y, xn.hw, xn.h, exit_pt[0], exit_pt[1], 1.2, 3.0, false, 0.5);
  tunnels.push_back(ent);
  tunnels.push_back(ext);
  ++degree[size_t(ent_node)];
  ++degree[size_t(exit_node)];
  for (size_t n = 0; n < nodes.size(); ++n)
    if (degree[n] == 1) ++L.dead_ends;

  // Start just inside the entrance, facing into the cave; exit at the far end of the exit tunnel.
  {
    const Sample* s0 = &ent.samples.front();
    for (const Sample& s : ent.samples)
      if (s.s >= 2.5) {
        s0 = &s;
        break;
      }
    const Sample& s1 =
        ent.samples[std::min(ent.samples.size() - 1, size_t(s0 - ent.samples.data()) + 2)];
    L.start = {s0->x, s0->y, s0->f + 0.5 * s0->h};
    L.start_yaw_deg = std::atan2(s1.y - s0->y, s1.x - s0->x) * 180.0 / kPi;
    const Sample& e = ext.samples.back();
    L.exit = {e.x, e.y, e.f + 0.5 * e.h};
  }

  auto near_chamber = [&](double x, double y, double extra) {
    for (const Chamber& c : L.chambers)
      if (std::hypot(x - c.centre[0], y - c.centre[1]) < 0.5 * c.width + 3.0 + extra) return true;
    return false;
  };
  auto near_node = [&](const Tunnel& T, const Sample& s, double d) {
    return s.s < d || T.samples.back().s - s.s < d;
  };
  auto in_throat_zone = [&](const Tunnel& T, const Sample& s) {
    return T.throat && std::abs(s.u - T.throat_s0) < T.throat_half + 4.5;
  };

  // Pockets: narrow dead ends leaving a tunnel wall.
  std::vector<std::array<double, 2>> pocket_mouths;
  for (int attempt = 0; attempt < 200 && int(L.pockets) < P.pockets; ++attempt) {
    const Tunnel& T = tunnels[size_t(rng.below(int(tunnels.size()) - 2))];
    if (T.samples.size() < 10) continue;
    const size_t i = size_t(rng.below(int(T.samples.size()) - 4)) + 2;
    const Sample& s = T.samples[i];
    if (near_node(T, s, 6.0) || in_throat_zone(T, s) || near_chamber(s.x, s.y, 2.0)) continue;
    const Sample& q = T.samples[i + 1];
    const double tl = std::hypot(q.x - s.x, q.y - s.y);
    const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
    const double nx = -(q.y - s.y) / tl * side, ny = (q.x - s.x) / tl * side;
    const double len = rng.uniform(3.0, 5.0);
    const double bend = rng.uniform(-0.4, 0.4);
    const double m0x = s.x + nx * (s.hw - 0.2), m0y = s.y + ny * (s.hw - 0.2);
    const double m1x = m0x + nx * 0.5 * len, m1y = m0y + ny * 0.5 * len;
    const double ex = m1x + 0.5 * len * (nx * std::cos(bend) - ny * std::sin(bend));
    const double ey = m1y + 0.5 * len * (ny * std::cos(bend) + nx * std::sin(bend));
    const double f = s.f + 0.25, h = std::max(2.0, s.h - 0.5);
    // Room around it: beyond its end and beside it, at least 1.5 m of rock to other tunnels.
    const Vec3 probe_end{ex + nx * 1.2, ey + ny * 1.2, f + 0.5 * h};
    const Vec3 probe_mid{m1x, m1y, f + 0.5 * h};
    if (probe_end[0] < 2.5 || probe_end[1] < 2.5 || probe_end[0] > P.sx - 2.5 ||
        probe_end[1] > P.sy - 2.5)
      continue;
    if (dist_to_other_groups(L, probe_end, T.group) < 2.0 ||
        dist_to_other_groups(L, probe_mid, T.group) < 1.5)
      continue;
    bool close = false;
    for (auto& m : pocket_mouths) close |= std::hypot(m[0] - m0x, m[1] - m0y) < 8.0;
    if (close || near_chamber(ex, ey, 2.0)) continue;
    pocket_mouths.push_back({m0x, m0y});
    const int g = L.segs.back().group + 1;
    add_seg(L, {m0x, m0y, f}, {m1x, m1y, f}, h, h, kSlotHalfWidth, kSlotHalfWidth, 1e9, 0.6, g);
    add_seg(L, {m1x, m1y, f}, {ex, ey, f}, h, h, kSlotHalfWidth, kSlotHalfWidth, 1e9, 0.6, g);
    L.tunnel_length += len;
    const double ax = m0x + nx * 1.2, ay = m0y + ny * 1.2;
    const double bx = m1x + (ex - m1x) * 0.5, by = m1y + (ey - m1y) * 0.5;
    L.slots.push_back(
        {"pocket", {ax, ay, f + 0.5 * h}, {bx, by, f + 0.5 * h}, 2 * kSlotHalfWidth, f, h});
    ++L.pockets;
    ++L.dead_ends;
  }

  // Rocks and measurement probes along the tunnels.
  for (size_t ti = 0; ti < tunnels.size(); ++ti) {
    const Tunnel& T = tunnels[ti];
    const bool entrance_or_exit = ti + 2 >= tunnels.size();
    double next_rock = rng.uniform(0.6 * P.rock_lo, 0.8 * P.rock_hi);
    for (size_t i = 1; i + 1 < T.samples.size(); ++i) {
      const Sample& s = T.samples[i];
      const Sample& q = T.samples[i + 1];
      const double tl = std::hypot(q.x - s.x, q.y - s.y);
      const double nx = -(q.y - s.y) / tl, ny = (q.x - s.x) / tl;
      const bool blocked = near_node(T, s, P.rock_node_gap) || in_throat_zone(T, s) ||
                           near_chamber(s.x, s.y, 0.0) || (entrance_or_exit && s.s < 8.0);
      bool near_pocket = false;
      for (auto& m : pocket_mouths) near_pocket |= std::hypot(m[0] - s.x, m[1] - s.y) < 3.0;
      if (!blocked && (i % 4) == 0) L.probes.push_back({{s.x, s.y, s.f + 0.5 * s.h}, nx, ny});
      if (s.s < next_rock) continue;
      next_rock = s.s + rng.uniform(P.rock_lo, P.rock_hi);
      if (blocked || near_pocket) continue;
      const double r = rng.uniform(0.5, 1.0);
      const double kind = rng.uniform();
      if (kind < 0.5) {  // wall
        const double p = std::min(rng.uniform(0.25, 0.8), 2 * s.hw - 1.2);
        if (p < 0.15) continue;
        const double side = kind < 0.25 ? -1.0 : 1.0;
        const double z = s.f + rng.uniform(0.6, s.h - 0.6);
        L.rocks.push_back(
            {s.x + side * nx * (s.hw + r - p), s.y + side * ny * (s.hw + r - p), z, r});
      } else {  // floor or ceiling
        const double p = std::min(rng.uniform(0.25, 0.7), s.h - 2.2);
        if (p < 0.15) continue;
        const double lat = rng.uniform(-0.5, 0.5) * s.hw;
        const double z = kind < 0.75 ? s.f - r + p : s.f + s.h + r - p;
        L.rocks.push_back({s.x + nx * lat, s.y + ny * lat, z, r});
      }
    }
  }

  double zl = 1e9, zh = -1e9;
  for (const Seg& s : L.segs) {
    zl = std::min({zl, s.fa, s.fb});
    zh = std::max({zh, s.fa + s.ha, s.fb + s.hb});
  }
  L.z_lo = zl - 1.0;
  L.z_hi = zh + 1.0;
  return L;
}

Layout make_primitive(const std::string& preset) {
  Layout L;
  L.preset = preset;
  // Coarse voxels, box faces half-way between voxel centres (exact planes), no adaptivity
  // (it moves vertices off the faces).
  L.voxel = 0.5;
  L.grid_offset = 0.25;
  L.adaptivity = 0.0;
  L.free_voxel = 0.25;
  L.noise_scale = 0;
  L.start = {0, 0, 1.5};
  L.start_yaw_deg = 0;
  if (preset == "wall") {  // a room whose +x wall stands 10 m ahead of the origin
    L.boxes.push_back({{-10, -10, 0}, {10, 10, 5}});
    L.exit = {9, 0, 1.5};
  } else if (preset == "corridor") {  // 2 m wide, 3 m high, 50 m long along +x
    L.boxes.push_back({{-5, -1, 0}, {45, 1, 3}});
    L.exit = {44, 0, 1.5};
  } else {  // box_room: 10 x 10 x 3 m around the origin
    L.boxes.push_back({{-5, -5, 0}, {5, 5, 3}});
    L.exit = {4, 4, 1.5};
  }
  const Box& b = L.boxes.front();
  L.fp_min = {b.lo[0], b.lo[1]};
  L.fp_max = {b.hi[0], b.hi[1]};
  L.z_lo = b.lo[2] - 1.0;
  L.z_hi = b.hi[2] + 1.0;
  L.nominal_height = b.hi[2] - b.lo[2];
  L.tunnel_length = preset == "corridor" ? 50.0 : 0.0;
  return L;
}

}  // namespace

std::vector<std::string> preset_names() {
  return {"paper", "small", "wall", "corridor", "box_room"};
}

Layout make_layout(const std::string& preset, uint64_t seed) {
  if (preset == "paper" || preset == "small") return make_cave(preset, seed);
  if (preset == "wall" || preset == "corridor" || preset == "box_room") {
    Layout L = make_primitive(preset);
    L.seed = seed;
    return L;
  }
  std::string names;
  for (const auto& n : preset_names()) names += (names.empty() ? "" : ", ") + n;
  throw InputError(located(
      "", "--preset", "unknown cave preset '" + preset + "' (expected one of: " + names + ")"));
}

double field(const Layout& L, const Vec3& p) {
  std::vector<uint32_t> all(L.segs.size());
  std::iota(all.begin(), all.end(), 0u);
  for (size_t i = 0; i < L.rocks.size(); ++i) all.push_back(uint32_t(i) | kRockBit);
  return eval_full(L, all.data(), all.size(), p[0], p[1], p[2]);
}

Blocks rasterise(const Layout& L, double band) {
  const double v = L.voxel;
  const double leaf = 8 * v;
  Blocks out;
  auto leaf_of = [&](double w) { return int32_t(std::floor(w / leaf)); };

  if (!L.boxes.empty()) {  // primitives: every leaf of the boxes' bounding region
    Vec3 lo = L.boxes[0].lo, hi = L.boxes[0].hi;
    for (const Box& b : L.boxes)
      for (int a = 0; a < 3; ++a) {
        lo[size_t(a)] = std::min(lo[size_t(a)], b.lo[size_t(a)]);
        hi[size_t(a)] = std::max(hi[size_t(a)], b.hi[size_t(a)]);
      }
    for (int32_t i = leaf_of(lo[0] - band - v); i <= leaf_of(hi[0] + band + v); ++i)
      for (int32_t j = leaf_of(lo[1] - band - v); j <= leaf_of(hi[1] + band + v); ++j)
        for (int32_t k = leaf_of(lo[2] - band - v); k <= leaf_of(hi[2] + band + v); ++k)
          out.origins.push_back({i * 8, j * 8, k * 8});
    out.values.resize(out.origins.size() * 512);
    tbb::parallel_for(size_t(0), out.origins.size(), [&](size_t b) {
      const auto& o = out.origins[b];
      float* dst = out.values.data() + b * 512;
      for (int x = 0; x < 8; ++x)
        for (int y = 0; y < 8; ++y)
          for (int z = 0; z < 8; ++z) {
            const double d =
                eval_full(L, nullptr, 0, (o[0] + x) * v + L.grid_offset,
                          (o[1] + y) * v + L.grid_offset, (o[2] + z) * v + L.grid_offset);
            dst[(x << 6) | (y << 3) | z] = float(std::clamp(d, -band, band));
          }
    });
    return out;
  }

  // Caves: candidate primitives per leaf from expanded bounding boxes.
  const double E = band + kAmpMax + kSminGroups + 0.3;
  std::vector<std::pair<uint64_t, uint32_t>> pairs;
  auto key = [](int32_t i, int32_t j, int32_t k) {
    return (uint64_t(uint32_t(i + (1 << 20))) << 42) | (uint64_t(uint32_t(j + (1 << 20))) << 21) |
           uint64_t(uint32_t(k + (1 << 20)));
  };
  auto mark = [&](const Vec3& lo, const Vec3& hi, uint32_t item) {
    for (int32_t i = leaf_of(lo[0]); i <= leaf_of(hi[0]); ++i)
      for (int32_t j = leaf_of(lo[1]); j <= leaf_of(hi[1]); ++j)
        for (int32_t k = leaf_of(lo[2]); k <= leaf_of(hi[2]); ++k)
          pairs.emplace_back(key(i, j, k), item);
  };
  for (size_t s = 0; s < L.segs.size(); ++s) {
    const Seg& g = L.segs[s];
    const double w = std::max(g.wa, g.wb) + E;
    mark({std::min(g.ax, g.bx) - w, std::min(g.ay, g.by) - w, std::min(g.fa, g.fb) - E},
         {std::max(g.ax, g.bx) + w, std::max(g.ay, g.by) + w,
          std::max(g.fa + g.ha, g.fb + g.hb) + E},
         uint32_t(s));
  }
  for (size_t r = 0; r < L.rocks.size(); ++r) {
    const Rock& k = L.rocks[r];
    const double w = k.r + E + kSmaxRocks;
    mark({k.x - w, k.y - w, k.z - w}, {k.x + w, k.y + w, k.z + w}, uint32_t(r) | kRockBit);
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());

  struct Cand {
    std::array<int32_t, 3> origin;
    size_t begin, end;
  };
  std::vector<Cand> cands;
  for (size_t i = 0; i < pairs.size();) {
    size_t j = i;
    while (j < pairs.size() && pairs[j].first == pairs[i].first) ++j;
    const uint64_t k = pairs[i].first;
    cands.push_back(
        {{(int32_t((k >> 42) & 0x1FFFFF) - (1 << 20)) * 8,
          (int32_t((k >> 21) & 0x1FFFFF) - (1 << 20)) * 8, (int32_t(k & 0x1FFFFF) - (1 << 20)) * 8},
         i,
         j});
    i = j;
  }
  std::vector<uint32_t> items(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) items[i] = pairs[i].second;

  // Evaluate every candidate leaf in parallel into its own slot; drop leaves that lie wholly
  // outside the band (rock) or wholly inside it (deep free space, filled by sign later).
  std::vector<float> vals(cands.size() * 512);
  std::vector<uint8_t> keep(cands.size(), 0);
  const double half_diag = std::sqrt(3.0) * 3.5 * v;
  tbb::parallel_for(size_t(0), cands.size(), [&](size_t b) {
    const Cand& c = cands[b];
    const uint32_t* it = items.data() + c.begin;
    const size_t n = c.end - c.begin;
    const double cx = (c.origin[0] + 3.5) * v, cy = (c.origin[1] + 3.5) * v,
                 cz = (c.origin[2] + 3.5) * v;
    double amp;
    const double dc = eval_candidates(L, it, n, cx, cy, cz, amp);
    const double slack = 1.35 * half_diag + kAmpMax + 1e-3;
    if (dc - slack > band || dc + slack < -band) return;
    float* dst = vals.data() + b * 512;
    bool any = false;
    for (int x = 0; x < 8; ++x)
      for (int y = 0; y < 8; ++y)
        for (int z = 0; z < 8; ++z) {
          const double d = eval_full(L, it, n, (c.origin[0] + x) * v, (c.origin[1] + y) * v,
                                     (c.origin[2] + z) * v);
          any |= std::abs(d) < band;
          dst[(x << 6) | (y << 3) | z] = float(std::clamp(d, -band, band));
        }
    keep[b] = any ? 1 : 0;
  });
  for (size_t b = 0; b < cands.size(); ++b) {
    if (!keep[b]) continue;
    out.origins.push_back(cands[b].origin);
    out.values.insert(out.values.end(), vals.begin() + long(b * 512),
                      vals.begin() + long(b * 512 + 512));
  }
  return out;
}

}  // namespace cavern::cavegen::detail
