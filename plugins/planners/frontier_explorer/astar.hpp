// A* on the finest level of an occupancy map, 26-neighbourhood, step costs res * {1, √2, √3}.
//
// A cell is traversable when it is not occupied, no occupied cell (as a cube of side res) comes
// closer to its centre than clearance_m, and it is known free -- except within
// start_relax_m of the start (the LIDAR cannot see the cells around the vehicle) and within
// goal_relax_m of the goal (a frontier borders unknown space), where unknown cells are
// allowed. Within start_relax_m the clearance is relaxed to start_clearance_m so that a
// vehicle pushed close to a wall can still leave. With 0 < tight_clearance_m < clearance_m,
// cells whose nearest occupied cube lies in [tight_clearance_m, clearance_m) are traversable
// too, each step into one costing tight_cost times its length: the path keeps the full
// clearance where it can and squeezes through narrower passages only where it must (a map
// whose walls are a cell thicker than the true ones would otherwise cut a cave into pieces).
// Costs are never below the step length, so the heuristic (distance to the goal minus
// goal_tolerance_m) is admissible and the path returned is a cheapest one.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_ASTAR_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_ASTAR_HPP

#include <unordered_map>
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore {

struct AStarParams {
  double clearance_m = 0.45;       // collision radius + margin
  double start_clearance_m = 0.3;  // clearance near the start
  double start_relax_m = 1.0;
  double goal_relax_m = 0.6;
  double goal_tolerance_m = 0.0;  // reached when a cell centre is this close to the goal
  size_t max_expansions = 200000;
  double tight_clearance_m = 0.0;  // > 0 and < clearance_m: narrower cells allowed, at a cost
  double tight_cost = 3.0;         // step cost factor (>= 1) into such a cell
  bool memo_states = true;  // false: read the map at every lookup (bench_astar's baseline)
};

struct AStarResult {
  bool found = false;
  std::vector<GridKey> cells;  // start ... goal
  std::vector<Vec3> path;      // cell centres (the first is the exact start position)
  double length_m = 0;
  size_t expansions = 0;
  bool goal_infeasible = false;  // no traversable cell near the goal (rejected without search)
  bool exhausted = false;        // gave up after max_expansions (the goal may be reachable)
};

class AStar {
 public:
  AStar(const OccupancyQuery& q, const AStarParams& p);
  AStarResult plan(const Vec3& start, const Vec3& goal);
  // Clearance class of k from its nearest occupied cube at distance d:
  // 2 if d >= clearance_m (or start_clearance_m when relaxed), 1 if only d >= tight_clearance_m
  // (never when relaxed), 0 otherwise.
  int clearance_class(const GridKey& k, bool relaxed = false);
  bool clear(const GridKey& k, bool relaxed = false) { return clearance_class(k, relaxed) == 2; }

 private:
  // 0 = blocked, 1 = tight, 2 = clear
  int traversable(const GridKey& k, const Vec3& start, const Vec3& goal);
  // The map's state of k, looked up once per AStar object (the map does not change while it
  // lives): a clearance check reads a ball of ~300 cells and neighbouring cells' balls overlap.
  CellState state(const GridKey& k);
  const OccupancyQuery& q_;
  AStarParams p_;
  bool tight_;
  std::vector<GridKey> ball_, ball_relaxed_;
  std::vector<double> ball_dist_;  // cube distance of each ball_ cell (ascending)
  std::unordered_map<uint64_t, uint8_t, PackedHash>
      cache_;  // bits 0-1: class + 1 (0 = not computed); bits 2-3: relaxed class + 1
  std::unordered_map<uint64_t, uint8_t, PackedHash> states_;  // CellState + 1 (0 = not read)
};

// Distance from a point to the cube of cell k.
double cell_distance(const OccupancyQuery& q, const Vec3& p, const GridKey& k);

}  // namespace cavern::explore

#endif
