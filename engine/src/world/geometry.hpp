// Exact closest-distance primitives on triangles and segments (double precision).
// Used by the ground-truth monitor's local triangle cache and by tests as brute force.
#ifndef CAVERN_WORLD_GEOMETRY_HPP
#define CAVERN_WORLD_GEOMETRY_HPP

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cavern::geom {

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
inline Eigen::Vector3d closest_point_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                              const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = va + vb + vc;
  if (!(std::fabs(denom) > 0)) {  // degenerate triangle: nearest of its edges
    Eigen::Vector3d best = a;
    double bd = (p - a).squaredNorm();
    auto edge = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
      const Eigen::Vector3d e = v - u;
      const double l2 = e.squaredNorm();
      const double s = l2 > 0 ? std::clamp((p - u).dot(e) / l2, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d q = u + s * e;
      const double d = (p - q).squaredNorm();
      if (d < bd) bd = d, best = q;
    };
    edge(a, b), edge(b, c), edge(c, a);
    return best;
  }
  const double v = vb / denom, w = vc / denom;
  return a + ab * v + ac * w;
}

inline double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                      const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return (p - closest_point_triangle(p, a, b, c)).norm();
}

// Squared distance between segments p1-q1 and p2-q2 (Ericson 5.1.9).
inline double segment_segment_distance2(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1,
                                        const Eigen::Vector3d& p2, const Eigen::Vector3d& q2) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s, t;
  if (a <= 0 && e <= 0) return r.squaredNorm();
  if (a <= 0) {
    s = 0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 0) {
      t = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).squaredNorm();
}

// True if segment p-q crosses triangle (a, b, c) (Moller-Trumbore on the segment's span).
inline bool segment_intersects_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                                        const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        const Eigen::Vector3d& c) {
  const Eigen::Vector3d d = q - p, e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (!(std::fabs(det) > 0)) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0 || u > 1) return false;
  const Eigen::Vector3d qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0 || u + v > 1) return false;
  const double t = inv * e2.dot(qv);
  return t >= 0 && t <= 1;
}

// Exact distance between segment p-q and triangle (a, b, c).
inline double segment_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                                        const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        const Eigen::Vector3d& c) {
  if (segment_intersects_triangle(p, q, a, b, c)) return 0.0;
  double d2 =
      std::min({segment_segment_distance2(p, q, a, b), segment_segment_distance2(p, q, b, c),
                segment_segment_distance2(p, q, c, a)});
  d2 = std::min(d2, (p - closest_point_triangle(p, a, b, c)).squaredNorm());
  d2 = std::min(d2, (q - closest_point_triangle(q, a, b, c)).squaredNorm());
  return std::sqrt(d2);
}

}  // namespace cavern::geom

#endif  // CAVERN_WORLD_GEOMETRY_HPP
