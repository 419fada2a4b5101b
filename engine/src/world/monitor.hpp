// Ground-truth collision monitor: the vehicle's collision sphere against the world mesh.
//
// step(t, p_prev, p) is called once per physics step with the sphere centre's motion over
// that step. A contact is reported when the swept sphere (the segment p_prev -> p inflated by
// the radius) touches the mesh, so a fast vehicle cannot tunnel through a thin wall between
// steps. Consecutive contact steps form one episode (collisions()).
//
// Cost. Exact queries are scheduled: distance to the mesh is 1-Lipschitz, so the last exact
// distance d at q bounds every later point x by d - |x - q|. Steps whose bound proves both
// "no contact" and "cannot lower the minimum clearance" cost a few flops. Otherwise the
// monitor uses a local triangle cache (all triangles within d0 + 2R of a centre c, gathered
// with one FCL distance and one FCL collide() and sorted by distance from c), which is exact
// for every point and segment within R of c; it is rebuilt when the vehicle leaves it. Far from
// the walls (more than 1 m) caches use a small R, and once one of them turns out large (the
// walls enclose the point) exact point queries there use one FCL distance each instead.
//
// min_clearance() is the exact minimum over the step end points (and the first p_prev) of
// distance(centre, mesh) - radius: the surface-to-mesh clearance, negative while the centre is
// closer to the surface than the radius.
#ifndef CAVERN_WORLD_MONITOR_HPP
#define CAVERN_WORLD_MONITOR_HPP

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "world/world.hpp"

namespace cavern {

struct MonitorStats {
  size_t steps = 0;
  size_t skipped = 0;          // steps decided by the Lipschitz bound alone
  size_t cache_builds = 0;     // each: one FCL distance + one FCL collide()
  size_t point_queries = 0;    // exact point distances from the cache
  size_t segment_queries = 0;  // exact swept contact checks from the cache
  size_t fcl_distance = 0;     // full FCL distance queries in all
};

class Monitor {
 public:
  Monitor(std::shared_ptr<const World> world, double radius);

  // One physics step ending at time t: the centre moved from p_prev to p. max_speed (m/s, a
  // bound on the speed over the run, <= 0 if unknown) only sizes the local cache.
  void step(double t, const Eigen::Vector3d& p_prev, const Eigen::Vector3d& p,
            double max_speed = 0);

  bool collided() const { return collisions_ > 0; }
  int collisions() const { return collisions_; }                  // contact episodes
  bool in_contact() const { return in_contact_; }                 // during the last step
  double first_collision_t() const { return first_t_; }           // NaN if none
  double min_clearance() const { return min_center_ - radius_; }  // +inf before the first step
  // Exact clearance at the last step's end point (computed on demand, cached).
  double last_clearance() const;
  double radius() const { return radius_; }
  const MonitorStats& stats() const { return stats_; }

 private:
  struct CachedTri {
    double dc;  // distance from the cache centre
    Eigen::Vector3d a, b, c;
  };
  void build_cache(const Eigen::Vector3d& centre, double d_centre) const;
  bool covers(const Eigen::Vector3d& x) const;
  double exact_point(const Eigen::Vector3d& x) const;  // centre distance
  double fcl_distance(const Eigen::Vector3d& x) const;
  bool segment_touches(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  void anchor(const Eigen::Vector3d& q, double d) const {
    anchor_q_ = q;
    anchor_d_ = d;
    has_anchor_ = true;
  }

  std::shared_ptr<const World> world_;
  double radius_;
  double max_speed_ = 0;
  int collisions_ = 0;
  bool in_contact_ = false;
  double first_t_ = std::numeric_limits<double>::quiet_NaN();
  double min_center_ = std::numeric_limits<double>::infinity();
  Eigen::Vector3d last_p_{0, 0, 0};
  bool has_last_ = false;
  mutable double last_d_ = -1;  // exact centre distance at last_p_, -1 unknown
  // Lipschitz anchor: an exact centre distance anchor_d_ at anchor_q_.
  mutable Eigen::Vector3d anchor_q_{0, 0, 0};
  mutable double anchor_d_ = 0;
  mutable bool has_anchor_ = false;
  // Local triangle cache.
  mutable bool has_cache_ = false;
  mutable bool cheap_far_caches_ = true;
  mutable Eigen::Vector3d cache_c_{0, 0, 0};
  mutable double cache_R_ = 0;
  mutable std::vector<CachedTri> cache_;
  mutable std::vector<int32_t> scratch_;
  mutable MonitorStats stats_;
};

}  // namespace cavern

#endif  // CAVERN_WORLD_MONITOR_HPP
