// The sensed obstacle cloud: the returned points of the latest scan (or the last K scans) in
// a nanoflann KD-tree. Rebuilt by update() when a scan completes, fixed in between (paper
// §II-A). All queries are const and thread-safe; abi() is the view filters and planners get.
#ifndef CAVERN_WORLD_OBSTACLES_HPP
#define CAVERN_WORLD_OBSTACLES_HPP

#include <cavern/plugin_abi.h>

#include <Eigen/Core>
#include <cstddef>
#include <deque>
#include <memory>
#include <vector>

namespace cavern {

struct Scan;

class Obstacles {
 public:
  Obstacles();
  ~Obstacles();
  Obstacles(const Obstacles&) = delete;
  Obstacles& operator=(const Obstacles&) = delete;

  // Adds the scan's world points and keeps those of the last keep_scans scans (>= 1).
  void update(const Scan& scan, int keep_scans = 1);
  // Replaces the cloud by these world points (3 per point); forgets earlier scans.
  void set_points(std::vector<double> points);
  void clear();

  size_t size() const { return points_.size() / 3; }
  bool empty() const { return points_.empty(); }
  const std::vector<double>& points() const { return points_; }
  Eigen::Vector3d point(size_t i) const {
    return {points_[3 * i], points_[3 * i + 1], points_[3 * i + 2]};
  }

  // Distance from p to the nearest point (+inf if empty); its index into *idx if non-null.
  double nearest(const Eigen::Vector3d& p, size_t* idx = nullptr) const;
  // Exact Euclidean distance from the box [lo, hi] to the nearest point (0 if one is inside;
  // +inf if empty). KD-tree descent pruned by the box-to-cell distance.
  double box_distance(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const;
  // Writes up to max_out indices of points within r of p, nearest first; returns how many
  // points are within r in all.
  size_t within(const Eigen::Vector3d& p, double r, size_t* out, size_t max_out) const;
  std::vector<size_t> within(const Eigen::Vector3d& p, double r) const;
  // The k nearest points' indices, nearest first; returns how many were written (min(k, size)).
  size_t k_nearest(const Eigen::Vector3d& p, size_t k, size_t* out) const;

  // The C view; valid while this object lives; its contents change on update().
  const cavern_obstacles& abi() const { return abi_; }

 private:
  void rebuild();
  struct Index;
  std::vector<double> points_;
  std::deque<std::vector<double>> history_;
  std::unique_ptr<Index> index_;
  cavern_obstacles abi_{};
};

}  // namespace cavern

#endif  // CAVERN_WORLD_OBSTACLES_HPP
