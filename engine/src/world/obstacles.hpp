// The sensed obstacle cloud: the returned points of the latest scan (or the last K scans),
// searched through nanoflann KD-trees. Changed by update() when a scan completes, fixed in
// between (paper §II-A). All queries are const and thread-safe; abi() is the view filters
// and planners get.
//
// With K > 1 scans kept, rebuilding one tree over all K scans at every scan cost about 60% of
// a cave run's CPU (session 4), and session 4's two trees (a big one rebuilt every
// round(sqrt(2K)) scans, a small one over the newer scans) still put each point into about
// sqrt(2K) builds: 7.4 for K = 30, 72 ms a scan, 4x the ray casting (session 8). The window is
// now a forest (the logarithmic method of Bentley and Saxe, 1980): each scan gets a tree of
// its own, and whenever the newest `base` trees hold the same number of scans they are
// rebuilt as one, up to trees of `max_tree_scans` scans. A point goes into at most
// 1 + log_base(max_tree_scans) builds (3 with the default 4 and 16), however large K is; a
// query visits at most about K / max_tree_scans + 1 + (base - 1) log_base(max_tree_scans)
// trees (9 for K = 30), newest first, each starting from the best found so far and skipped
// whole when its bounding box is no nearer. bench_world --obstacles measured (4, 16) against
// (2, 4 / 8 / 16 / 32) and (3, 9): as cheap to update as the cheapest, with queries as fast
// as any but (2, 16) and (2, 32), whose updates cost 1.8x and 2.1x.
// Scans that leave the window are a prefix of the oldest tree's points, skipped by every
// query until the whole tree has left. The answers are those of one tree over the window;
// indices refer to points(), the window oldest first.
//
// Near memory (set_near_memory, off by default): a spinning LIDAR's fan misses what is close
// above and below the sensor (a VLP-16 sees +/-15 degrees: 0.13 m up and down at 0.5 m), so a
// surface seen from afar can leave the window while the vehicle is next to it. With a radius
// R, the points of scans that leave the window are kept while they are within R of the
// newest scan's sensor origin, one per voxel of the given size (the first kept, an actual
// measured point). They follow the window in points() and are searched as one more tree,
// rebuilt at every update (it holds at most the voxels of a ball of radius R).
//
// Extra points (set_extra, e.g. the faces where unknown space begins): not measured, they
// follow the near memory in points() and are searched as one more tree by abi() and by the
// queries with extra = true; sensed_abi() and the queries with extra = false see only the
// measured points (its count excludes them; they are last, so its indices are the same).
// update() and set_points() drop them.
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
  // How scan trees are merged (see the file comment).
  struct Shape {
    int base = 4;
    int max_tree_scans = 16;
  };
  Obstacles();
  explicit Obstacles(Shape shape);
  ~Obstacles();
  Obstacles(const Obstacles&) = delete;
  Obstacles& operator=(const Obstacles&) = delete;

  // Adds the scan's world points and keeps those of the last keep_scans scans (>= 1). With
  // windowed = false, one tree is rebuilt over the window every time (faster queries).
  void update(const Scan& scan, int keep_scans = 1, bool windowed = true);
  // Keeps expired points within radius_m of the sensor (see the file comment); 0 turns it
  // off. Takes effect at the next update().
  void set_near_memory(double radius_m, double voxel_m);
  // Points of the near memory (the last ones of points()).
  size_t near_size() const { return near_count_; }
  // Replaces the cloud by these world points (3 per point); forgets earlier scans.
  void set_points(std::vector<double> points);
  void clear();
  // Replaces the extra points (3 per point; see the file comment) until the next update().
  void set_extra(std::vector<double> points);
  size_t extra_size() const { return extra_count_; }
  // Measured points: the window and the near memory.
  size_t sensed_size() const { return size() - extra_count_; }

  size_t size() const { return (buf_.size() - begin_) / 3; }
  bool empty() const { return size() == 0; }
  // The window's coordinates (3 per point), contiguous; valid until the next update().
  const double* data() const { return buf_.data() + begin_; }
  // A copy of them (for tests and inspection).
  std::vector<double> points() const { return {buf_.begin() + long(begin_), buf_.end()}; }
  Eigen::Vector3d point(size_t i) const {
    const double* p = data() + 3 * i;
    return {p[0], p[1], p[2]};
  }

  // The queries search the extra points too unless extra = false.
  // Distance from p to the nearest point (+inf if empty); its index into *idx if non-null.
  double nearest(const Eigen::Vector3d& p, size_t* idx = nullptr, bool extra = true) const;
  // Exact Euclidean distance from the box [lo, hi] to the nearest point (0 if one is inside;
  // +inf if empty). KD-tree descent pruned by the box-to-cell distance.
  double box_distance(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                      bool extra = true) const;
  // True if a point lies in the box [lo, hi] (box_distance == 0, without looking farther:
  // only the tree cells that meet the box are visited).
  bool any_in_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, bool extra = true) const;
  // Writes up to max_out indices of points within r of p, nearest first; returns how many
  // points are within r in all.
  size_t within(const Eigen::Vector3d& p, double r, size_t* out, size_t max_out,
                bool extra = true) const;
  std::vector<size_t> within(const Eigen::Vector3d& p, double r) const;
  // The k nearest points' indices, nearest first; returns how many were written (min(k, size)).
  size_t k_nearest(const Eigen::Vector3d& p, size_t k, size_t* out, bool extra = true) const;

  // Points put into a tree build so far (the rebuild work; a window of K scans rebuilt whole
  // at every scan would be K scans' worth per scan).
  size_t points_indexed() const { return points_indexed_; }
  // Trees a query visits now (at most; some are skipped by their bounding box).
  size_t trees() const;

  // The C view; valid while this object lives; its contents change on update().
  const cavern_obstacles& abi() const { return abi_; }
  // The same without the extra points.
  const cavern_obstacles& sensed_abi() const { return sensed_abi_; }

 private:
  // The squared box distance if below best, else best (the trees pruned by it).
  double box_distance2_below(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double best,
                             bool extra) const;
  struct Tree;
  struct Node;  // a tree over consecutive scans of the window
  struct Part;  // a tree, the prefix of its points to skip, and its offset into points()
  // Runs a nanoflann search with result set rs over every part (defined in the .cpp).
  template <class Set>
  void search(Set& rs, const Eigen::Vector3d& p, bool extra) const;
  // Takes the extra points off the end of the buffer.
  void drop_extra();
  void add_scan_tree(size_t scan);  // the window's scan-th scan, then merges
  // One tree over the whole window (windowed = false, set_points()), replacing the forest.
  void index_whole_window(uint64_t first, uint64_t last, std::vector<size_t> scan_points);
  void find_parts();
  void publish();

  Shape shape_;
  // The window, oldest scan first, is buf_[begin_, end): scans leaving it only move begin_,
  // and the buffer is compacted once the dead prefix outgrows the window (each point is
  // moved about once, instead of the whole window at every scan).
  std::vector<double> buf_;
  size_t begin_ = 0;
  std::deque<size_t> scan_points_;  // points of each scan of the window
  std::deque<uint64_t> scan_id_;    // their sequence numbers
  uint64_t next_id_ = 0;
  std::vector<Node> forest_;  // oldest first; covers the window
  std::vector<Part> parts_;   // newest first, what queries visit
  size_t points_indexed_ = 0;
  uint64_t state_ = 0;  // changes at every update (see nearest())
  double near_radius_ = 0, near_voxel_ = 0.05;
  size_t near_count_ = 0;                                  // the last near_count_ points of buf_
  Eigen::Vector3d near_origin_ = Eigen::Vector3d::Zero();  // the newest sensor origin
  std::unique_ptr<Tree> near_tree_;   // over them (windowed; else in the whole tree)
  size_t extra_count_ = 0;            // the last extra_count_ points of buf_
  std::unique_ptr<Tree> extra_tree_;  // over them
  cavern_obstacles abi_{}, sensed_abi_{};
};

}  // namespace cavern

#endif  // CAVERN_WORLD_OBSTACLES_HPP
