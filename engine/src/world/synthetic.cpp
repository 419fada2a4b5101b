#include "world/synthetic.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>

namespace cavern::synthetic {

namespace {
int32_t add_vertex(Mesh& m, const Eigen::Vector3d& v) {
  m.vertices.insert(m.vertices.end(), {v.x(), v.y(), v.z()});
  return int32_t(m.vertices.size() / 3 - 1);
}
void add_tri(Mesh& m, int32_t a, int32_t b, int32_t c) {
  m.indices.insert(m.indices.end(), {a, b, c});
}
Eigen::Vector3d vtx(const Mesh& m, size_t i) {
  return {m.vertices[3 * i], m.vertices[3 * i + 1], m.vertices[3 * i + 2]};
}
std::ofstream open_out(const std::string& path, bool binary) {
  std::ofstream f(path, binary ? std::ios::binary : std::ios::out);
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  f.precision(17);
  return f;
}
}  // namespace

void append(Mesh& to, const Mesh& from) {
  const int32_t base = int32_t(to.vertices.size() / 3);
  to.vertices.insert(to.vertices.end(), from.vertices.begin(), from.vertices.end());
  for (int32_t i : from.indices) to.indices.push_back(base + i);
}

Mesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n) {
  Mesh m;
  n = std::max(1, n);
  // Each face: fixed axis a at value lo or hi, spanned by axes u, v.
  for (int a = 0; a < 3; ++a) {
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      const int32_t base = int32_t(m.vertices.size() / 3);
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d p;
          p[a] = side ? hi[a] : lo[a];
          p[u] = lo[u] + (hi[u] - lo[u]) * i / n;
          p[v] = lo[v] + (hi[v] - lo[v]) * j / n;
          add_vertex(m, p);
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const int32_t q00 = base + i * (n + 1) + j, q10 = q00 + (n + 1), q01 = q00 + 1,
                        q11 = q10 + 1;
          if (side) {
            add_tri(m, q00, q10, q11), add_tri(m, q00, q11, q01);
          } else {
            add_tri(m, q00, q11, q10), add_tri(m, q00, q01, q11);
          }
        }
    }
  }
  return m;
}

Mesh icosphere(const Eigen::Vector3d& centre, double radius, int subdivisions) {
  Mesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const double base[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                              {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                              {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& b : base) add_vertex(m, Eigen::Vector3d(b[0], b[1], b[2]).normalized());
  m.indices = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
               4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
               6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int32_t, int32_t>, int32_t> mid;
    auto midpoint = [&](int32_t a, int32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const int32_t v = add_vertex(m, (vtx(m, size_t(a)) + vtx(m, size_t(b))).normalized());
      mid.emplace(key, v);
      return v;
    };
    std::vector<int32_t> next;
    next.reserve(m.indices.size() * 4);
    for (size_t f = 0; f < m.indices.size(); f += 3) {
      const int32_t a = m.indices[f], b = m.indices[f + 1], c = m.indices[f + 2];
      const int32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    m.indices.swap(next);
  }
  for (size_t i = 0; i < m.vertices.size(); i += 3)
    for (int k = 0; k < 3; ++k) m.vertices[i + k] = centre[k] + radius * m.vertices[i + k];
  return m;
}

Eigen::Vector3d noisy_tube_centre(double length, double s) {
  // A flat closed loop (an ellipse with wiggles) of the given length, about 1.6 m up and down.
  const double a = length / (2 * M_PI * 1.2), b = 0.4 * a;
  const double th = 2 * M_PI * s;
  return {a * std::cos(th) + 0.05 * a * std::sin(7 * th),
          b * std::sin(th) + 0.05 * a * std::cos(5 * th), 1.6 * std::sin(3 * th)};
}

Mesh noisy_tube(size_t triangles, double length, double radius, uint64_t seed) {
  // rings x sides grid on a closed loop: 2 * rings * sides triangles, quads about square.
  const double circumference = 2 * M_PI * radius;
  const double ratio = length / circumference;  // rings / sides for square quads
  int sides = std::max(8, int(std::sqrt(double(triangles) / (2 * ratio))));
  int rings = std::max(8, int(double(triangles) / (2.0 * sides)));
  auto hash = [seed](uint64_t i) {
    uint64_t z = seed * 0x9E3779B97F4A7C15ull + i + 0x632BE59BD9B4E019ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  };
  Mesh m;
  m.vertices.reserve(size_t(rings) * sides * 3);
  for (int i = 0; i < rings; ++i) {
    const double s = double(i) / rings;
    const Eigen::Vector3d c = noisy_tube_centre(length, s);
    const Eigen::Vector3d tang =
        (noisy_tube_centre(length, s + 1e-6) - noisy_tube_centre(length, s - 1e-6)).normalized();
    const Eigen::Vector3d n1 = tang.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d n2 = n1.cross(tang);
    for (int j = 0; j < sides; ++j) {
      const double ph = 2 * M_PI * j / sides;
      // Smooth-ish bumps plus fine roughness.
      const double bump = 0.15 * std::sin(3 * ph + 11 * 2 * M_PI * s) * std::cos(17 * 2 * M_PI * s);
      const double rough = 0.05 * (hash(uint64_t(i) * uint64_t(sides) + uint64_t(j)) - 0.5);
      const double r = radius * (1 + bump) + rough;
      add_vertex(m, c + r * (std::cos(ph) * n1 + std::sin(ph) * n2));
    }
  }
  m.indices.reserve(size_t(rings) * sides * 6);
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sides; ++j) {
      const int32_t a = i * sides + j, b = i * sides + (j + 1) % sides;
      const int32_t c = ((i + 1) % rings) * sides + j,
                    d = ((i + 1) % rings) * sides + (j + 1) % sides;
      add_tri(m, a, c, d);
      add_tri(m, a, d, b);
    }
  return m;
}

void write_ply_binary(const Mesh& m, const std::string& path) {
  auto f = open_out(path, true);
  const size_t nv = m.vertices.size() / 3, nt = m.indices.size() / 3;
  f << "ply\nformat binary_little_endian 1.0\nelement vertex " << nv
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << nt
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::vector<char> buf;
  buf.reserve(nv * 12 + nt * 13);
  for (double v : m.vertices) {
    const float x = float(v);
    const char* p = reinterpret_cast<const char*>(&x);
    buf.insert(buf.end(), p, p + 4);
  }
  for (size_t t = 0; t < nt; ++t) {
    buf.push_back(3);
    const char* p = reinterpret_cast<const char*>(&m.indices[3 * t]);
    buf.insert(buf.end(), p, p + 12);
  }
  f.write(buf.data(), std::streamsize(buf.size()));
  if (!f) throw std::runtime_error(path + ": write failed");
}

void write_ply_ascii(const Mesh& m, const std::string& path) {
  auto f = open_out(path, false);
  const size_t nv = m.vertices.size() / 3, nt = m.indices.size() / 3;
  f << "ply\nformat ascii 1.0\nelement vertex " << nv
    << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << nt
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t i = 0; i < nv; ++i)
    f << m.vertices[3 * i] << ' ' << m.vertices[3 * i + 1] << ' ' << m.vertices[3 * i + 2] << '\n';
  for (size_t t = 0; t < nt; ++t)
    f << "3 " << m.indices[3 * t] << ' ' << m.indices[3 * t + 1] << ' ' << m.indices[3 * t + 2]
      << '\n';
  if (!f) throw std::runtime_error(path + ": write failed");
}

void write_obj(const Mesh& m, const std::string& path) {
  auto f = open_out(path, false);
  for (size_t i = 0; i < m.vertices.size(); i += 3)
    f << "v " << m.vertices[i] << ' ' << m.vertices[i + 1] << ' ' << m.vertices[i + 2] << '\n';
  for (size_t t = 0; t < m.indices.size(); t += 3)
    f << "f " << m.indices[t] + 1 << ' ' << m.indices[t + 1] + 1 << ' ' << m.indices[t + 2] + 1
      << '\n';
  if (!f) throw std::runtime_error(path + ": write failed");
}

void write_stl_ascii(const Mesh& m, const std::string& path) {
  auto f = open_out(path, false);
  f << "solid cavern\n";
  for (size_t t = 0; t < m.indices.size(); t += 3) {
    const Eigen::Vector3d a = vtx(m, size_t(m.indices[t])), b = vtx(m, size_t(m.indices[t + 1])),
                          c = vtx(m, size_t(m.indices[t + 2]));
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() > 0) n.normalize();
    f << "facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\nouter loop\n";
    for (const auto* v : {&a, &b, &c})
      f << "vertex " << v->x() << ' ' << v->y() << ' ' << v->z() << '\n';
    f << "endloop\nendfacet\n";
  }
  f << "endsolid cavern\n";
  if (!f) throw std::runtime_error(path + ": write failed");
}

}  // namespace cavern::synthetic
