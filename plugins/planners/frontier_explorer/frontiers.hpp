// Frontier cells (free cells with at least one unknown 6-neighbour at the finest level),
// maintained incrementally from the cells a scan changed, and their clustering. With
// horizontal_only, only the 4 horizontal face neighbours count: a free cell whose only
// unknown neighbours are above or below it (the floor and ceiling that a LIDAR with a
// +-15 deg fan leaves unseen next to its path, and cannot see by flying there) is not a
// frontier.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_FRONTIERS_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_FRONTIERS_HPP

#include <unordered_set>
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore {

struct Cluster {
  Vec3 centroid{};
  size_t size = 0;
  GridKey target;  // the member closest to the centroid
  std::vector<GridKey> members;
};

struct ClusterParams {
  double radius_m = 1.5;  // a member lies within this distance of its cluster's seed cell
  int min_size = 1;       // smaller clusters are dropped
};

class Frontiers {
 public:
  explicit Frontiers(bool horizontal_only = false) : horizontal_only_(horizontal_only) {}
  static bool is_frontier(const OccupancyQuery& q, const GridKey& k, bool horizontal_only = false);

  // Re-examines the changed cells and their 6-neighbours (only they can change status).
  void update(const OccupancyQuery& q, const std::vector<GridKey>& changed);
  bool contains(const GridKey& k) const { return cells_.count(pack(k)) != 0; }
  size_t size() const { return cells_.size(); }
  std::vector<GridKey> cells() const;  // sorted by packed key (deterministic)

  // Greedy region growing over 26-connected frontier cells, seeds in key order; a cell joins
  // the current cluster if it is within radius_m of the seed. Cells in `exclude` (packed
  // keys) are left out as if they were not frontiers.
  std::vector<Cluster> clusters(
      const OccupancyQuery& q, const ClusterParams& p,
      const std::unordered_set<uint64_t, PackedHash>* exclude = nullptr) const;

 private:
  bool horizontal_only_ = false;
  std::unordered_set<uint64_t, PackedHash> cells_;
};

}  // namespace cavern::explore

#endif
