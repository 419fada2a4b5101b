#include "cavegen/mesh_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace cavetest {
namespace {
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 vert(const Mesh& m, uint32_t i) {
  return {double(m.xyz[3 * i]), double(m.xyz[3 * i + 1]), double(m.xyz[3 * i + 2])};
}
}  // namespace

EdgeReport check_edges(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, std::array<int, 2>> e;  // (lo,hi) -> [lo->hi, hi->lo]
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = m.tris[3 * t + size_t(k)], b = m.tris[3 * t + size_t((k + 1) % 3)];
      auto& c = e[{std::min(a, b), std::max(a, b)}];
      ++c[a < b ? 0 : 1];
    }
  EdgeReport r;
  r.edges = e.size();
  for (const auto& [k, c] : e) {
    if (c[0] + c[1] != 2) ++r.not_two;
    if (c[0] > 1 || c[1] > 1) ++r.same_dir;
  }
  return r;
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    v += dot(vert(m, m.tris[3 * t]), cross(vert(m, m.tris[3 * t + 1]), vert(m, m.tris[3 * t + 2])));
  return v / 6.0;
}

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

TriGrid::TriGrid(const Mesh& m, double cell) : m_(m), cell_(cell) {
  double x1 = -1e30, y1 = -1e30;
  x0_ = y0_ = 1e30;
  for (size_t i = 0; i < m.vertex_count(); ++i) {
    x0_ = std::min(x0_, double(m.xyz[3 * i]));
    y0_ = std::min(y0_, double(m.xyz[3 * i + 1]));
    x1 = std::max(x1, double(m.xyz[3 * i]));
    y1 = std::max(y1, double(m.xyz[3 * i + 1]));
  }
  z1_ = -1e30;
  for (size_t i = 0; i < m.vertex_count(); ++i) z1_ = std::max(z1_, double(m.xyz[3 * i + 2]));
  x1_ = x1;
  y1_ = y1;
  x0_ -= cell;
  y0_ -= cell;
  nx_ = int((x1 - x0_) / cell) + 2;
  ny_ = int((y1 - y0_) / cell) + 2;
  cells_.resize(size_t(nx_) * size_t(ny_));
  for (uint32_t t = 0; t < m.triangle_count(); ++t) {
    double lx = 1e30, ly = 1e30, hx = -1e30, hy = -1e30;
    for (int k = 0; k < 3; ++k) {
      const Vec3 v = vert(m, m.tris[3 * t + uint32_t(k)]);
      lx = std::min(lx, v[0]);
      ly = std::min(ly, v[1]);
      hx = std::max(hx, v[0]);
      hy = std::max(hy, v[1]);
    }
    for (int i = int((lx - x0_) / cell); i <= int((hx - x0_) / cell); ++i)
      for (int j = int((ly - y0_) / cell); j <= int((hy - y0_) / cell); ++j)
        cells_[size_t(i) + size_t(nx_) * size_t(j)].push_back(t);
  }
}

Vec3 TriGrid::centroid(size_t t) const {
  const Vec3 a = vert(m_, m_.tris[3 * t]), b = vert(m_, m_.tris[3 * t + 1]),
             c = vert(m_, m_.tris[3 * t + 2]);
  return {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
}

Vec3 TriGrid::normal(size_t t) const {
  const Vec3 a = vert(m_, m_.tris[3 * t]), b = vert(m_, m_.tris[3 * t + 1]),
             c = vert(m_, m_.tris[3 * t + 2]);
  Vec3 n = cross(sub(b, a), sub(c, a));
  const double l = std::sqrt(dot(n, n));
  return {n[0] / l, n[1] / l, n[2] / l};
}

bool TriGrid::tri_hit(uint32_t t, const Vec3& o, const Vec3& d, double& tt) const {
  const Vec3 a = vert(m_, m_.tris[3 * t]), b = vert(m_, m_.tris[3 * t + 1]),
             c = vert(m_, m_.tris[3 * t + 2]);
  const Vec3 e1 = sub(b, a), e2 = sub(c, a), p = cross(d, e2);
  const double det = dot(e1, p);
  if (std::abs(det) < 1e-14) return false;
  const double inv = 1.0 / det;
  const Vec3 s = sub(o, a);
  const double u = dot(s, p) * inv;
  if (u < 0 || u > 1) return false;
  const Vec3 q = cross(s, e1);
  const double v = dot(d, q) * inv;
  if (v < 0 || u + v > 1) return false;
  tt = dot(e2, q) * inv;
  return tt >= 0;
}

template <class F>
void TriGrid::march(const Vec3& o, const Vec3& dir, double tmax, F&& visit) const {
  const double h = std::hypot(dir[0], dir[1]);
  const double step = h > 1e-9 ? 0.25 * cell_ / h : tmax + 1;
  int li = -1, lj = -1;
  for (double t = 0;; t += step) {
    const double tc = std::min(t, tmax);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj) {
        const int i = int((o[0] + dir[0] * tc - x0_) / cell_) + di;
        const int j = int((o[1] + dir[1] * tc - y0_) / cell_) + dj;
        if (i < 0 || j < 0 || i >= nx_ || j >= ny_) continue;
        if (di == 0 && dj == 0 && i == li && j == lj) continue;
        if (!visit(cells_[size_t(i) + size_t(nx_) * size_t(j)], tc)) return;
      }
    li = int((o[0] + dir[0] * tc - x0_) / cell_);
    lj = int((o[1] + dir[1] * tc - y0_) / cell_);
    if (t >= tmax) return;
  }
}

double TriGrid::ray(const Vec3& o, const Vec3& dir, double tmax) const {
  double best = tmax;
  march(o, dir, tmax, [&](const std::vector<uint32_t>& c, double tc) {
    for (uint32_t t : c) {
      double tt;
      if (tri_hit(t, o, dir, tt) && tt < best) best = tt;
    }
    return best > tc - 2 * cell_;
  });
  return best;
}

size_t TriGrid::crossings(const Vec3& o, const Vec3& dir, double tmax) const {
  std::set<uint32_t> hit;
  march(o, dir, tmax, [&](const std::vector<uint32_t>& c, double) {
    for (uint32_t t : c) {
      double tt;
      if (tri_hit(t, o, dir, tt) && tt <= tmax) hit.insert(t);
    }
    return true;
  });
  return hit.size();
}

bool TriGrid::inside(const Vec3& p) const {
  const Vec3 d{0.5773, 0.6123, 0.5402};
  const double l = std::sqrt(dot(d, d));
  const Vec3 u{d[0] / l, d[1] / l, d[2] / l};
  // The ray leaves the mesh's bounding box (all components of u are positive) after t_exit.
  const double t_exit = std::max(
      0.0, std::min({(x1_ - p[0]) / u[0], (y1_ - p[1]) / u[1], (z1_ - p[2]) / u[2]}) + 1.0);
  return crossings(p, u, t_exit) % 2 == 1;
}

double TriGrid::tri_dist(uint32_t t, const Vec3& p) const {
  // Closest point on triangle (Ericson, Real-Time Collision Detection 5.1.5).
  const Vec3 a = vert(m_, m_.tris[3 * t]), b = vert(m_, m_.tris[3 * t + 1]),
             c = vert(m_, m_.tris[3 * t + 2]);
  const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  auto len = [&](const Vec3& q) { return std::sqrt(dot(sub(p, q), sub(p, q))); };
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return len(a);
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return len(b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return len({a[0] + v * ab[0], a[1] + v * ab[1], a[2] + v * ab[2]});
  }
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return len(c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return len({a[0] + w * ac[0], a[1] + w * ac[1], a[2] + w * ac[2]});
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return len({b[0] + w * (c[0] - b[0]), b[1] + w * (c[1] - b[1]), b[2] + w * (c[2] - b[2])});
  }
  const double den = 1.0 / (va + vb + vc);
  const double v = vb * den, w = vc * den;
  return len(
      {a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w, a[2] + ab[2] * v + ac[2] * w});
}

double TriGrid::distance(const Vec3& p, double rmax) const {
  double best = rmax;
  const int i0 = std::max(0, int((p[0] - rmax - x0_) / cell_)),
            i1 = std::min(nx_ - 1, int((p[0] + rmax - x0_) / cell_));
  const int j0 = std::max(0, int((p[1] - rmax - y0_) / cell_)),
            j1 = std::min(ny_ - 1, int((p[1] + rmax - y0_) / cell_));
  for (int i = i0; i <= i1; ++i)
    for (int j = j0; j <= j1; ++j)
      for (uint32_t t : cells_[size_t(i) + size_t(nx_) * size_t(j)])
        best = std::min(best, tri_dist(t, p));
  return best;
}

bool connected(const FreeGrid& g, const std::vector<uint8_t>& ok, const Vec3& a, const Vec3& b) {
  auto nearest = [&](const Vec3& p) -> long {
    std::array<uint32_t, 3> c;
    if (!g.voxel_of(p, c)) return -1;
    long best = -1;
    int bd = 1 << 30;
    for (int dk = -2; dk <= 2; ++dk)
      for (int dj = -2; dj <= 2; ++dj)
        for (int di = -2; di <= 2; ++di) {
          const long i = long(c[0]) + di, j = long(c[1]) + dj, k = long(c[2]) + dk;
          if (i < 0 || j < 0 || k < 0 || i >= long(g.nx) || j >= long(g.ny) || k >= long(g.nz))
            continue;
          const size_t n = g.index(uint32_t(i), uint32_t(j), uint32_t(k));
          if (ok[n] && di * di + dj * dj + dk * dk < bd) {
            bd = di * di + dj * dj + dk * dk;
            best = long(n);
          }
        }
    return best;
  };
  const long s = nearest(a), e = nearest(b);
  if (s < 0 || e < 0) return false;
  std::vector<uint8_t> seen(ok.size(), 0);
  std::deque<size_t> q{size_t(s)};
  seen[size_t(s)] = 1;
  const size_t sz = size_t(g.nx) * g.ny;
  while (!q.empty()) {
    const size_t n = q.front();
    q.pop_front();
    if (n == size_t(e)) return true;
    const size_t i = n % g.nx, j = (n / g.nx) % g.ny, k = n / sz;
    const long nb[6] = {i > 0 ? long(n - 1) : -1,    i + 1 < g.nx ? long(n + 1) : -1,
                        j > 0 ? long(n - g.nx) : -1, j + 1 < g.ny ? long(n + g.nx) : -1,
                        k > 0 ? long(n - sz) : -1,   k + 1 < g.nz ? long(n + sz) : -1};
    for (long m : nb)
      if (m >= 0 && ok[size_t(m)] && !seen[size_t(m)]) {
        seen[size_t(m)] = 1;
        q.push_back(size_t(m));
      }
  }
  return false;
}

}  // namespace cavetest
