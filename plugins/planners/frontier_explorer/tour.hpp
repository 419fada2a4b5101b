// Visiting order of frontier clusters as an open tour (session 31): the shortest path found
// from the vehicle through every cluster target once, by straight-line distance, instead of
// taking the best-scored cluster alone. A greedy choice leaves a small frontier just behind
// the vehicle for a larger one ahead and has to come back for it later from far away; a tour
// takes it on the way when that makes the whole round shorter (the idea of a global tour over
// frontiers, as in FUEL, Zhou et al., RA-L 2021, there solved as an ATSP over path costs).
//
// The tour is built nearest-neighbour first, then improved by 2-opt (reversing a stretch)
// and or-opt (moving a stretch of 1-3 targets elsewhere, either way round) until neither
// shortens it. Both are exact local searches on the straight-line lengths: the result is never
// longer than the nearest-neighbour tour, and no single such move shortens it.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_TOUR_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_TOUR_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore {

// The order (indices into pts) in which an open path from start visits every point once.
// Deterministic: ties go to the lower index, moves are tried in a fixed order.
std::vector<size_t> open_tour(const Vec3& start, const std::vector<Vec3>& pts);

// The same on a symmetric distance matrix over n + 1 nodes, node 0 the start;
// the order is of nodes 1..n, as indices 0..n-1.
std::vector<size_t> open_tour(const std::vector<std::vector<double>>& d);

// The flown path as a graph (tour_distance "flown"): a node every spacing_m of flight, linked
// to the node before it and to every node within link_m (where the vehicle came back), so
// that its distances run through space the vehicle has flown, not through rock as the
// straight line does between two galleries side by side.
class FlownGraph {
 public:
  explicit FlownGraph(double spacing_m = 1.0, double link_m = 1.5);
  void add(const Vec3& p);  // with every position; a node once spacing_m from the last one
  size_t size() const { return nodes_.size(); }
  const Vec3& node(size_t i) const { return nodes_[i]; }
  size_t nearest(const Vec3& p) const;  // size() > 0; ties: lower index
  // Dijkstra over the links. With pred, pred[i] is the node before i on its shortest route
  // (pred[from] = from; size() where unreached); with usable, a link (i, j) between nodes not
  // consecutive in flight is followed only where usable(i, j) holds.
  std::vector<double> distances_from(size_t from, std::vector<size_t>* pred = nullptr,
                                     const std::function<bool(size_t, size_t)>& usable = {}) const;
  // The nodes from the search's start to `to`, both included, from distances_from's pred.
  static std::vector<size_t> route(const std::vector<size_t>& pred, size_t to);

 private:
  double spacing_m_, link_m_;
  std::vector<Vec3> nodes_;
  std::vector<std::vector<std::pair<size_t, double>>> links_;
  std::unordered_map<uint64_t, std::vector<size_t>> cells_;  // nodes by link_m cell
  uint64_t cell(const Vec3& p, int dx = 0, int dy = 0, int dz = 0) const;
};

// The tour's matrix over start and pts through the graph: d(a, b) = |a - n_a| + D(n_a, n_b) +
// |n_b - b|, n_a the node nearest a, D the graph's distance; the straight line while the graph
// is empty.
std::vector<std::vector<double>> flown_distances(const FlownGraph& g, const Vec3& start,
                                                 const std::vector<Vec3>& pts);

// The length of the open path from start through pts in that order.
double open_tour_length(const Vec3& start, const std::vector<Vec3>& pts,
                        const std::vector<size_t>& order);

}  // namespace cavern::explore

#endif
