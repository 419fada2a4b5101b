// A* on the finest level of an occupancy map, 26-neighbourhood, step costs res * {1, √2, √3}.
//
// A cell is traversable when it is not occupied, no occupied cell (as a cube of side res) comes
// closer to its centre than clearance_m, and it is known free -- except within
// start_relax_m of the start (the LIDAR cannot see the cells around the vehicle) and within
// goal_relax_m of the goal (a frontier borders unknown space), where unknown cells are
// allowed. Within start_relax_m the clearance is relaxed to start_clearance_m so that a
// vehicle pushed close to a wall can still leave; such cells cost as full ones, or, with
// relaxed_start_tight, tight_cost per step unless they have the full clearance (and tight
// cells keep their class), so paths keep the full clearance near the start where they can
// (session 26: at full cost, replans near a corner cut it at start_clearance_m).
// With 0 < tight_clearance_m < clearance_m, cells whose nearest occupied cube lies in
// [tight_clearance_m, clearance_m) are traversable too, each step into one costing tight_cost
// times its length: the path keeps the full clearance where it can and squeezes through
// narrower passages only where it must (a map whose walls are a cell thicker than the true
// ones would otherwise cut a cave into pieces). Costs are never below the step length, so the
// heuristic (distance to the goal minus goal_tolerance_m) is admissible and the path returned
// is a cheapest one.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_ASTAR_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_ASTAR_HPP

#include <functional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore {

struct AStarParams {
  double clearance_m = 0.45;       // collision radius + margin
  double start_clearance_m = 0.3;  // clearance near the start
  double start_relax_m = 1.0;
  bool relaxed_start_tight = false;  // relaxed-only cells near the start cost tight_cost
  double goal_relax_m = 0.6;
  double goal_tolerance_m = 0.0;  // reached when a cell centre is this close to the goal
  size_t max_expansions = 200000;
  double tight_clearance_m = 0.0;  // > 0 and < clearance_m: narrower cells allowed, at a cost
  double tight_cost = 3.0;         // step cost factor (>= 1) into such a cell
  bool memo_states = true;  // false: read the map at every lookup (bench_astar's baseline)
  // Cells (packed keys) that are never traversable whatever the map says: the explorer's
  // no-go zones, passages the vehicle was held in front of (explorer.hpp). Not owned.
  const std::unordered_set<uint64_t>* no_go = nullptr;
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

// plan_best(): one uniform-cost search from the start towards several goals at once, each
// with a prize; it returns the path to the goal of highest prize - weight * path cost. The
// search stops once no goal left unreached can score higher (the cost of a goal not reached
// yet is at least the cost of the cell being expanded), so the choice is exact among the
// goals, at the price of a search as wide as that bound. Unknown cells are allowed within
// goal_relax_m of any goal, so a path to one goal may cross the unknown fringe of another.
struct BestTargetResult {
  AStarResult path;             // to goals[best]; path.found is false when none was reached
  int best = -1;
  std::vector<double> cost;     // path cost per goal; +inf if not reached
  std::vector<bool> infeasible;  // no traversable cell near the goal (not searched for)
  bool complete = false;  // every reachable cell was expanded: unreached goals are unreachable
};

class AStar {
 public:
  AStar(const OccupancyQuery& q, const AStarParams& p);
  AStarResult plan(const Vec3& start, const Vec3& goal);
  BestTargetResult plan_best(const Vec3& start, const std::vector<Vec3>& goals,
                             const std::vector<double>& prize, double weight);
  // Clearance class of k from its nearest occupied cube at distance d:
  // 2 if d >= clearance_m (or start_clearance_m when relaxed), 1 if only d >= tight_clearance_m
  // (never when relaxed), 0 otherwise.
  int clearance_class(const GridKey& k, bool relaxed = false);
  bool clear(const GridKey& k, bool relaxed = false) { return clearance_class(k, relaxed) == 2; }
  // Line of sight for shortcut_path: every cell the segment a-b passes (sampled every quarter
  // cell) is known free, not a no-go cell, and has the full clearance (class 2).
  bool segment_clear(const Vec3& a, const Vec3& b);

 private:
  // 0 = blocked, 1 = tight, 2 = clear; unknown cells are allowed near the start and within
  // goal_relax_m of one of the goals
  int traversable(const GridKey& k, const Vec3& start, const std::vector<Vec3>& goals);
  // some cell within goal_tolerance_m of the goal is traversable (or is the start)
  bool goal_feasible(const Vec3& start, const Vec3& goal, const std::vector<Vec3>& goals);
  struct Tree;  // the search's records (astar.cpp)
  // Best-first search over traversable cells from start, ordered by cost + h; visit(k, cost)
  // is called on each expanded cell in order and returns true to stop there. Fills the
  // expansion count and `exhausted` of stats; returns the cell it stopped at (0 and
  // *stopped false when the open set ran out).
  uint64_t search(const Vec3& start, const std::vector<Vec3>& goals,
                  const std::function<double(const GridKey&)>& h,
                  const std::function<bool(const GridKey&, double)>& visit, Tree& tree,
                  AStarResult& stats, bool* stopped);
  // the path from the start to cell `to` of a finished search
  void extract(const Tree& tree, uint64_t to, const Vec3& start, AStarResult& res) const;
  // The map's state of k, looked up once per AStar object (the map does not change while it
  // lives): a clearance check reads a ball of ~300 cells and neighbouring cells' balls overlap.
  CellState state(const GridKey& k) { return static_cast<CellState>(state_bits(k) & 3); }
  // state(k) in bits 0-1, bit 2 set if k is a no-go cell (one memo lookup for both)
  uint8_t state_bits(const GridKey& k);
  const OccupancyQuery& q_;
  AStarParams p_;
  bool tight_;
  std::vector<GridKey> ball_, ball_relaxed_;
  std::vector<double> ball_dist_;  // cube distance of each ball_ cell (ascending)
  std::unordered_map<uint64_t, uint8_t, PackedHash>
      cache_;  // bits 0-1: class + 1 (0 = not computed); bits 2-3: relaxed class + 1
  std::unordered_map<uint64_t, uint8_t, PackedHash> states_;  // state_bits + 8 (0 = not read)
};

// String-pulling of an A* path (ExplorerParams::shortcut_run_m): from each point kept, the
// path goes straight to the last point of a run of points that segment_clear reaches from it
// (tried in order until the first that it does not), at most max_run_m along the path away.
// The result is a polyline through points of the path, densified to about `step` between
// them; each of its segments has the full clearance or is one step of the path itself. A grid
// path's 45-degree zig-zags become straight lines, whose spline bends only where the cave
// does (the bend limit read the zig-zags as curvature).
std::vector<Vec3> shortcut_path(AStar& astar, const std::vector<Vec3>& path, double max_run_m,
                                double step);

// Distance from a point to the cube of cell k.
double cell_distance(const OccupancyQuery& q, const Vec3& p, const GridKey& k);

}  // namespace cavern::explore

#endif
