// OctoMapper: the planner's OctoMap (an octomap::OcTree behind a pimpl, so that the heavy
// OctoMap headers stay in octo_map.cpp) and the scan insertion policies.
//
// Insert policies (MapParams::policy):
//   "full"   the baseline: octomap insertPointCloud() of every returned point of the scan
//            from one origin (the mean of the per-point sensor origins), max range
//            insert_max_range_m; points farther away carve free space up to that range.
//            Misses (rays with no return) are not inserted.
//   "dedup"  one ray per distinct endpoint voxel (the first point that lands in it, from its
//            own sensor origin), rays longer than insert_max_range_m truncated to free rays,
//            misses inserted as free rays of miss_range_m (one per distinct end voxel); the
//            free and occupied cells of the whole scan are collected into key sets first
//            (computeRayKeys) and each cell is updated once (occupied wins), so a cell gets at
//            most one update per scan, as in insertPointCloud. Cells already clamped free
//            are remembered in a hash set and skipped (their miss update is a no-op in
//            OctoMap): the map is the same, without one octree search per cell and scan.
//   "early"  as "dedup", but each ray's cells are walked from the endpoint back towards the
//            sensor and the walk stops at the first cell already collected by another ray of
//            the same scan. LOSSY, kept for the benchmark only: on a synthetic room scan it
//            lost 25 % of dedup's known cells and many frontiers (rays that share a cell near
//            their end still diverge before the sensor) for ~40 % less CPU.
// Measured (tests/exploration, a 16 x 10 x 4 m room, two 28,800-ray scans): "dedup" traces
// 4,237 rays instead of 28,800 and yields the same occupied cells as "full" and 98.9 % of its
// known cells (+32 cells full does not have); every frontier cell of "full" has a "dedup"
// frontier within 2 cells.
// All policies use change detection: changed() lists the cells that became known or changed
// between free and occupied since the last take_changed(), which the frontier tracker uses to
// stay incremental.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_OCTO_MAP_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_OCTO_MAP_HPP

#include <cavern/plugin_abi.h>

#include <memory>
#include <string>
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore {

struct MapParams {
  double resolution_m = 0.2;
  double insert_max_range_m = 20.0;
  double miss_range_m = 10.0;    // free ray length for misses ("dedup"/"early"); 0 = ignore misses
  std::string policy = "dedup";  // full | dedup | early
  double prob_hit = 0.7;
  double prob_miss = 0.4;
};

struct InsertStats {
  size_t points = 0;      // returned points in the scan
  size_t misses = 0;      // rays without return in the scan
  size_t rays = 0;        // rays actually traced
  size_t free_cells = 0;  // cells updated as free
  size_t occ_cells = 0;   // cells updated as occupied
  size_t changed = 0;     // cells that became known or flipped
  double cpu_s = 0;       // thread CPU time of the insertion
};

class OctoMapper : public OccupancyQuery {
 public:
  explicit OctoMapper(const MapParams& p);
  ~OctoMapper() override;
  OctoMapper(const OctoMapper&) = delete;
  OctoMapper& operator=(const OctoMapper&) = delete;

  InsertStats insert(const cavern_scan& scan);

  // Cells changed since the last call (became known, or flipped free <-> occupied), and the
  // subset of them that is occupied now. take_changed() clears both.
  std::vector<GridKey> take_changed(std::vector<GridKey>* now_occupied = nullptr);

  CellState state(const GridKey& k) const override;
  double resolution() const override;
  bool known(const Vec3& p) const;
  CellState state_at(const Vec3& p) const;  // the state of p's cell (as known(): search())
  // The planner ABI's known() and cell_state() over n points (3n doubles): 1 / 0, and
  // CAVERN_CELL_UNKNOWN / FREE / OCCUPIED.
  void known(const double* pts, size_t n, uint8_t* out) const;
  void cell_state(const double* pts, size_t n, uint8_t* out) const;

  // Hand building (tests): sets a cell to clamped free or occupied.
  void set_cell(const GridKey& k, CellState s);
  // Every known cell at the finest level (pruned nodes expanded), with its state (tests).
  std::vector<std::pair<GridKey, CellState>> known_cells() const;

  void save(const std::string& path) const;  // OctoMap .bt (written to path.tmp, renamed)
  // Replaces the map by an OctoMap .bt file (a run's map.bt) of the same resolution.
  void load(const std::string& path);
  size_t num_nodes() const;
  size_t memory_bytes() const;
  const MapParams& params() const { return p_; }

 private:
  struct Impl;
  MapParams p_;
  std::unique_ptr<Impl> impl_;
};

double thread_cpu_s();

}  // namespace cavern::explore

#endif
