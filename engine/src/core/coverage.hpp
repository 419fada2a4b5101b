// Coverage of the ground-truth free space by a planner's map (DESIGN.md, Metrics), and when
// each part of it became known.
//
// coverage = the share of the ground-truth free voxels (their centres) whose map cell is
// known, free or occupied. Known cells never become unknown again, so update() asks the map
// only about the voxels not known yet, and records for each voxel the first update that found
// it known (the run loop updates once a simulated second, so times are on that grid).
//
// write_map() gives RUN_DIR/coverage_map.csv, the top-down view `cavern plot` draws
// (exploration.png): one row per (x, y) column of the grid that holds free voxels, sorted by
// x then y:
//   x, y     the column's voxel centre (m, world)
//   free     free voxels in the column
//   known    of them, known at the last update
//   t_first  when the first of them became known (s; nan if none did)
//   t_all    when the last of them became known (s; nan unless all did)
#ifndef CAVERN_CORE_COVERAGE_HPP
#define CAVERN_CORE_COVERAGE_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <ostream>
#include <vector>

namespace cavern {

class CoverageTracker {
 public:
  // known(points, count, flags): flags[i] = 1 if the map knows the cell of point i; false
  // when the query failed.
  using Known = std::function<bool(const double*, size_t, uint8_t*)>;

  // free_centres: 3 numbers per ground-truth free voxel.
  explicit CoverageTracker(std::vector<double> free_centres);

  size_t total() const { return t_known_.size(); }
  // Queries the voxels not known yet and stamps those known now with `now`. Returns false,
  // with nothing changed, if the query failed.
  bool update(double now, const Known& known);
  // 1 - (voxels not known) / total; NaN without voxels.
  double coverage() const;
  void write_map(std::ostream& out) const;

 private:
  std::vector<double> free_;           // every centre, 3 per voxel
  std::vector<double> pending_;        // centres of the voxels not known yet
  std::vector<uint32_t> pending_idx_;  // their indices into free_
  std::vector<double> t_known_;        // per voxel: when it became known, NaN before
  std::vector<uint8_t> flags_;         // scratch
};

}  // namespace cavern

#endif  // CAVERN_CORE_COVERAGE_HPP
