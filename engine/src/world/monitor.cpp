#include "world/monitor.hpp"

#include <algorithm>
#include <stdexcept>

#include "world/geometry.hpp"

namespace cavern {

namespace {
// Caches are built only where the centre is at most this far from the mesh (m).
constexpr double kCacheMaxDistance = 1.0;
// Far caches (beyond kCacheMaxDistance) are given up once one holds more triangles than this.
constexpr size_t kFarCacheMaxTriangles = 2000;
}  // namespace

Monitor::Monitor(std::shared_ptr<const World> world, double radius)
    : world_(std::move(world)), radius_(radius) {
  if (!world_) throw std::invalid_argument("Monitor: no world");
  if (!(radius >= 0) || !std::isfinite(radius))
    throw std::invalid_argument("Monitor: radius must be finite and >= 0");
}

double Monitor::fcl_distance(const Eigen::Vector3d& x) const {
  ++stats_.fcl_distance;
  return world_->distance(x);
}

bool Monitor::covers(const Eigen::Vector3d& x) const {
  return has_cache_ && (x - cache_c_).norm() <= cache_R_;
}

void Monitor::build_cache(const Eigen::Vector3d& centre, double d_centre) const {
  ++stats_.cache_builds;
  // Valid for R of travel: about 0.05 s at the speed bound, at least the radius (needed for the
  // swept check to be exact) and 0.25 m, at most 1 m.
  // Far from the walls the cache holds the shell d0 .. d0 + 2R: keep R small there.
  const double R = d_centre > kCacheMaxDistance
                       ? std::max(radius_, 0.25)
                       : std::max({radius_, 0.25, std::min(1.0, 0.05 * max_speed_)});
  const double gather = (d_centre + 2 * R) * (1 + 1e-9) + 1e-9;
  world_->triangles_within(centre, gather, scratch_);
  cache_.clear();
  cache_.reserve(scratch_.size());
  for (int32_t id : scratch_) {
    const auto t = world_->triangle(size_t(id));
    cache_.push_back({geom::point_triangle_distance(centre, t[0], t[1], t[2]), t[0], t[1], t[2]});
  }
  std::sort(cache_.begin(), cache_.end(),
            [](const CachedTri& a, const CachedTri& b) { return a.dc < b.dc; });
  // A far cache that gathered many triangles (enclosing geometry: a tunnel seen from its axis)
  // costs more than the FCL distances it saves: stop building far caches.
  if (d_centre > kCacheMaxDistance && cache_.size() > kFarCacheMaxTriangles)
    cheap_far_caches_ = false;
  cache_c_ = centre;
  cache_R_ = R;
  has_cache_ = true;
}

// Exact centre-to-mesh distance at x. Within the cache: the nearest triangle to x lies within
// d(c) + 2R of c, and each cached triangle T obeys d(x, T) >= d(c, T) - |x - c|, which stops
// the scan of the sorted list early.
double Monitor::exact_point(const Eigen::Vector3d& x) const {
  double d;
  if (!covers(x)) {
    d = fcl_distance(x);
    // Far from the walls a cache would hold every triangle within d + 2R: not worth it; such
    // queries are rare once the minimum clearance is small (the bound skips them).
    if (d <= kCacheMaxDistance || cheap_far_caches_) build_cache(x, d);
  } else {
    ++stats_.point_queries;
    const double dx = (x - cache_c_).norm();
    d = std::numeric_limits<double>::infinity();
    for (const CachedTri& t : cache_) {
      if (t.dc - dx >= d) break;
      d = std::min(d, geom::point_triangle_distance(x, t.a, t.b, t.c));
    }
  }
  anchor(x, d);
  return d;
}

// True if some point of the segment a-b is within radius of the mesh. Long segments are cut
// into pieces no longer than the cache radius.
bool Monitor::segment_touches(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const double len = (b - a).norm();
  const int pieces = std::max(1, int(std::ceil(len / 0.25)));
  for (int i = 0; i < pieces; ++i) {
    const Eigen::Vector3d x0 = a + (b - a) * (double(i) / pieces);
    const Eigen::Vector3d x1 = a + (b - a) * (double(i + 1) / pieces);
    if (!covers(x0) || !covers(x1)) {
      const double d = fcl_distance(x1);
      anchor(x1, d);
      if (d - (x1 - x0).norm() > radius_) continue;  // this piece cannot touch
      build_cache(x1, d);
    }
    ++stats_.segment_queries;
    const double e = std::max((x0 - cache_c_).norm(), (x1 - cache_c_).norm());
    for (const CachedTri& t : cache_) {
      if (t.dc - e > radius_) break;
      if (geom::segment_triangle_distance(x0, x1, t.a, t.b, t.c) <= radius_) return true;
    }
  }
  return false;
}

void Monitor::step(double t, const Eigen::Vector3d& p_prev, const Eigen::Vector3d& p,
                   double max_speed) {
  ++stats_.steps;
  if (max_speed > 0) max_speed_ = max_speed;
  if (!has_last_) min_center_ = std::min(min_center_, exact_point(p_prev));
  bool decided_by_bound = true;

  // Swept contact: every point of the segment is within max(|p_prev - q|, |p - q|) of the anchor.
  const double e = std::max((p_prev - anchor_q_).norm(), (p - anchor_q_).norm());
  bool contact = false;
  if (anchor_d_ - e <= radius_) {
    contact = segment_touches(p_prev, p);
    decided_by_bound = false;
  }
  // Minimum clearance at the step's end point.
  last_d_ = -1;
  const double lb = anchor_d_ - (p - anchor_q_).norm();
  if (lb < min_center_) {
    last_d_ = exact_point(p);
    min_center_ = std::min(min_center_, last_d_);
    decided_by_bound = false;
  }
  if (decided_by_bound) ++stats_.skipped;

  if (contact && !in_contact_) {
    ++collisions_;
    if (std::isnan(first_t_)) first_t_ = t;
  }
  in_contact_ = contact;
  last_p_ = p;
  has_last_ = true;
}

double Monitor::last_clearance() const {
  if (!has_last_) return std::numeric_limits<double>::infinity();
  if (last_d_ < 0) last_d_ = exact_point(last_p_);
  return last_d_ - radius_;
}

}  // namespace cavern
