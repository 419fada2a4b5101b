#include "viewer/scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace cavern::viewer {
namespace {

constexpr double kPi = 3.14159265358979323846;

uint8_t u8(double v) { return uint8_t(std::clamp(std::lround(v), 0L, 255L)); }

CVertex cv(const V3& p, Rgba c) {
  return {{float(p.x()), float(p.y()), float(p.z())}, {c.r, c.g, c.b, c.a}};
}

Rgba shade(Rgba c, const V3& n) {
  static const V3 sun = V3(0.3, 0.5, 0.81).normalized();
  const double l = 0.45 + 0.55 * std::abs(n.normalized().dot(sun));
  return {u8(c.r * l), u8(c.g * l), u8(c.b * l), c.a};
}

void tri(Overlays& ov, const V3& a, const V3& b, const V3& c, Rgba col) {
  const Rgba s = shade(col, (b - a).cross(c - a));
  ov.triangles.push_back(cv(a, s));
  ov.triangles.push_back(cv(b, s));
  ov.triangles.push_back(cv(c, s));
}

Rgba lerp_rgb(Rgba a, Rgba b, double f) {
  return {u8(a.r + (b.r - a.r) * f), u8(a.g + (b.g - a.g) * f), u8(a.b + (b.b - a.b) * f),
          u8(a.a + (b.a - a.a) * f)};
}

Rgba ramp(const Rgba* stops, int n, double u) {
  u = std::clamp(std::isfinite(u) ? u : 0.0, 0.0, 1.0) * (n - 1);
  const int i = std::min(int(u), n - 2);
  return lerp_rgb(stops[i], stops[i + 1], u - i);
}

}  // namespace

void Image::blend(int x, int y, Rgba c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  uint8_t* p = &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
  const double a = c.a / 255.0;
  p[0] = u8(p[0] * (1 - a) + c.r * a);
  p[1] = u8(p[1] * (1 - a) + c.g * a);
  p[2] = u8(p[2] * (1 - a) + c.b * a);
  p[3] = 255;
}

Eigen::Matrix4f Camera::view() const {
  const Eigen::Vector3d f = (target - eye).normalized();
  Eigen::Vector3d u = up.normalized();
  if (std::abs(f.dot(u)) > 0.999) u = std::abs(f.y()) < 0.9 ? V3(0, 1, 0) : V3(1, 0, 0);
  const Eigen::Vector3d s = f.cross(u).normalized();
  const Eigen::Vector3d uu = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = uu.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -uu.dot(eye);
  m(2, 3) = f.dot(eye);
  return m.cast<float>();
}

Eigen::Matrix4f Camera::proj(double aspect) const {
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  const double n = near_m, f = far_m;
  if (ortho) {
    const double t = ortho_half_h, r = ortho_half_h * aspect;
    p(0, 0) = 1 / r;
    p(1, 1) = 1 / t;
    p(2, 2) = -2 / (f - n);
    p(2, 3) = -(f + n) / (f - n);
    p(3, 3) = 1;
  } else {
    const double t = 1 / std::tan(fov_y_deg * kPi / 360);
    p(0, 0) = t / aspect;
    p(1, 1) = t;
    p(2, 2) = -(f + n) / (f - n);
    p(2, 3) = -2 * f * n / (f - n);
    p(3, 2) = -1;
  }
  return p.cast<float>();
}

Rgba colormap_speed(double u) {
  static const Rgba s[] = {{48, 18, 59, 255},   {62, 108, 233, 255}, {26, 228, 182, 255},
                           {164, 252, 60, 255}, {250, 186, 57, 255}, {228, 70, 10, 255},
                           {122, 4, 3, 255}};
  return ramp(s, 7, u);
}

Rgba colormap_backup(double u) {
  static const Rgba s[] = {{255, 230, 30, 255}, {90, 200, 120, 255}, {30, 80, 230, 255}};
  return ramp(s, 3, u);
}

Rgba with_alpha(Rgba c, uint8_t a) { return {c.r, c.g, c.b, a}; }

Eigen::Matrix3d rpy_matrix(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, V3::UnitZ()) * Eigen::AngleAxisd(pitch, V3::UnitY()) *
          Eigen::AngleAxisd(roll, V3::UnitX()))
      .toRotationMatrix();
}

void add_ribbon(Overlays& ov, const std::vector<V3>& pts, const std::vector<Rgba>& cols,
                double width_m, const Camera& cam) {
  if (pts.size() < 2) return;
  const double hw = width_m / 2;
  auto side = [&](size_t i) {
    V3 d = (i + 1 < pts.size() ? pts[i + 1] : pts[i]) - (i > 0 ? pts[i - 1] : pts[i]);
    V3 view = cam.ortho ? cam.forward() : (pts[i] - cam.eye);
    V3 s = d.cross(view);
    const double n = s.norm();
    if (n < 1e-12) return V3(0, 0, 0);
    return V3(s / n * hw);
  };
  V3 s0 = side(0);
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const V3 s1 = side(i + 1);
    const Rgba c0 = cols[std::min(i, cols.size() - 1)];
    const Rgba c1 = cols[std::min(i + 1, cols.size() - 1)];
    const V3 a = pts[i] - s0, b = pts[i] + s0, c = pts[i + 1] + s1, d = pts[i + 1] - s1;
    ov.triangles.push_back(cv(a, c0));
    ov.triangles.push_back(cv(b, c0));
    ov.triangles.push_back(cv(c, c1));
    ov.triangles.push_back(cv(a, c0));
    ov.triangles.push_back(cv(c, c1));
    ov.triangles.push_back(cv(d, c1));
    s0 = s1;
  }
}

void add_wire_box(Overlays& ov, const V3& lo, const V3& hi, Rgba c) {
  auto corner = [&](int k) {
    return V3((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
  };
  for (int k = 0; k < 8; ++k)
    for (int b = 1; b <= 4; b <<= 1)
      if (!(k & b)) {
        ov.lines.push_back(cv(corner(k), c));
        ov.lines.push_back(cv(corner(k | b), c));
      }
}

void add_solid_box(Overlays& ov, const V3& centre, const V3& half, const Eigen::Matrix3d& R,
                   Rgba c) {
  V3 p[8];
  for (int k = 0; k < 8; ++k)
    p[k] = centre + R * V3((k & 1) ? half.x() : -half.x(), (k & 2) ? half.y() : -half.y(),
                           (k & 4) ? half.z() : -half.z());
  static const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                              {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : f) {
    tri(ov, p[q[0]], p[q[1]], p[q[2]], c);
    tri(ov, p[q[0]], p[q[2]], p[q[3]], c);
  }
}

void add_sphere(Overlays& ov, const V3& centre, double radius, Rgba c, int rings) {
  const int segs = 2 * rings;
  auto pt = [&](int i, int j) {
    const double th = kPi * i / rings, ph = 2 * kPi * j / segs;
    return V3(centre +
              radius * V3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
  };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      const V3 a = pt(i, j), b = pt(i + 1, j), d = pt(i + 1, j + 1), e = pt(i, j + 1);
      const Rgba s = shade(c, (a + b + d + e) / 4 - centre);
      for (const V3& v : {a, b, d, a, d, e}) ov.triangles.push_back(cv(v, s));
    }
}

void add_ring(Overlays& ov, const V3& centre, const V3& normal, double r_in, double r_out, Rgba c,
              int segments) {
  const V3 n = normal.normalized();
  const V3 u = (std::abs(n.z()) < 0.9 ? n.cross(V3::UnitZ()) : n.cross(V3::UnitX())).normalized();
  const V3 v = n.cross(u);
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2 * kPi * i / segments, a1 = 2 * kPi * (i + 1) / segments;
    const V3 d0 = std::cos(a0) * u + std::sin(a0) * v, d1 = std::cos(a1) * u + std::sin(a1) * v;
    const V3 p0 = centre + r_in * d0, p1 = centre + r_out * d0, p2 = centre + r_out * d1,
             p3 = centre + r_in * d1;
    for (const V3& q : {p0, p1, p2, p0, p2, p3}) ov.triangles.push_back(cv(q, c));
  }
}

void add_quadrotor(Overlays& ov, const V3& pos, double roll, double pitch, double yaw, double arm_m,
                   Rgba body) {
  const Eigen::Matrix3d R = rpy_matrix(roll, pitch, yaw);
  add_solid_box(ov, pos, V3(0.3, 0.2, 0.12) * arm_m, R, body);
  // Nose marker: forward is body +x.
  add_solid_box(ov, pos + R * V3(0.35 * arm_m, 0, 0.05 * arm_m), V3(0.1, 0.06, 0.06) * arm_m, R,
                {240, 240, 240, 255});
  const Rgba arm{60, 60, 60, 255};
  for (int k = 0; k < 4; ++k) {
    const double a = kPi / 4 + k * kPi / 2;
    const V3 dir(std::cos(a), std::sin(a), 0);
    const Eigen::Matrix3d Ra = R * Eigen::AngleAxisd(a, V3::UnitZ()).toRotationMatrix();
    add_solid_box(ov, pos + R * (dir * arm_m * 0.5), V3(0.5 * arm_m, 0.04 * arm_m, 0.03 * arm_m),
                  Ra, arm);
    const V3 hub = pos + R * (dir * arm_m + V3(0, 0, 0.06 * arm_m));
    const Rgba rotor = k < 2 ? Rgba{230, 80, 60, 200} : Rgba{70, 140, 230, 200};  // front/back
    add_ring(ov, hub, R.col(2), 0.0, 0.42 * arm_m, rotor, 20);
  }
}

void add_grid(Overlays& ov, double x0, double x1, double y0, double y1, double z0, double spacing,
              Rgba c) {
  if (spacing <= 0) return;
  const double gx0 = std::floor(x0 / spacing) * spacing, gy0 = std::floor(y0 / spacing) * spacing;
  for (double x = gx0; x <= x1 + 1e-9; x += spacing) {
    ov.lines.push_back(cv(V3(x, y0, z0), c));
    ov.lines.push_back(cv(V3(x, y1, z0), c));
  }
  for (double y = gy0; y <= y1 + 1e-9; y += spacing) {
    ov.lines.push_back(cv(V3(x0, y, z0), c));
    ov.lines.push_back(cv(V3(x1, y, z0), c));
  }
}

}  // namespace cavern::viewer
