// The sensed obstacle cloud: the returned points of the latest scan (or the last K scans),
// searched through nanoflann KD-trees. Changed by update() when a scan completes, fixed in
// between (paper §II-A). All queries are const and thread-safe; abi() is the view filters
// and planners get.
//
// With K > 2 scans kept, rebuilding one tree over all K scans at every scan cost about 60% of
// a cave run's CPU. Instead there are two trees: a big one over the K scans of the window
// when it was built, rebuilt every G = round(sqrt(2K)) scans, and a small one over the scans
// that came after it, rebuilt at every scan. Points of the big tree that have left the window
// (always a prefix of its points, scans being kept oldest first) are skipped by every query.
// Each point is in a tree build about K/G + (G-1)/2 times instead of K (4 instead of 10 for
// K = 10). The answers are those of one tree over the window: every query takes the minimum
// over both trees with the first tree's best as the second's bound; indices refer to
// points(), the window oldest first.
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

  // Adds the scan's world points and keeps those of the last keep_scans scans (>= 1). With
  // windowed = false, one tree is rebuilt over the window every time (faster queries).
  void update(const Scan& scan, int keep_scans = 1, bool windowed = true);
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

  // Points put into a tree build so far (the rebuild work; a window of K scans rebuilt whole
  // at every scan would be K scans' worth per scan).
  size_t points_indexed() const { return points_indexed_; }
  // Scans between rebuilds of the big tree when `keep_scans` are kept.
  static int group_for(int keep_scans);

  // The C view; valid while this object lives; its contents change on update().
  const cavern_obstacles& abi() const { return abi_; }

 private:
  struct Tree;
  struct Part;  // a tree, the prefix of its points to skip, and its offset into points()
  size_t parts(Part* out) const;
  // Runs a nanoflann search with result set rs over every part (defined in the .cpp).
  template <class Set>
  void search(Set& rs, const Eigen::Vector3d& p) const;
  void publish();

  std::vector<double> points_;               // the window, oldest scan first
  std::deque<std::vector<double>> history_;  // the window's scans
  std::deque<uint64_t> history_id_;          // their sequence numbers
  uint64_t next_id_ = 0;
  std::unique_ptr<Tree> big_, small_;
  bool big_from_history_ = false;          // false after set_points()
  uint64_t big_first_ = 0, big_last_ = 0;  // sequence numbers of the big tree's scans
  std::vector<size_t> big_scan_points_;    // points per scan in the big tree, oldest first
  size_t big_skip_ = 0;                    // leading big-tree points outside the window
  size_t points_indexed_ = 0;
  cavern_obstacles abi_{};
};

}  // namespace cavern

#endif  // CAVERN_WORLD_OBSTACLES_HPP
