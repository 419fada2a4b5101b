// Unknown space as an obstacle: the faces where a map stops knowing space, near the vehicle.
//
// A LIDAR's fan leaves space unseen (a VLP-16 sees +/-15 degrees; occluded corners), and a
// filter that measures safety against the sensed cloud alone treats all of it as free: at
// 5 m/s a wall can enter the cloud while the vehicle is already stopping towards it (session
// 14). With sensors.obstacles.unknown, the run loop asks the planner's map (known()) about
// the cells of a ball around the vehicle after each scan, and gives the filters the centre of
// every face between an unknown cell and a known one, as extra obstacle points
// (Obstacles::set_extra): a trajectory the filter accepts then stays clear of space nobody
// has seen. Faces near the start position are left out (the vehicle starts in a volume
// assumed free: it sits there). Metrics and the planner keep the sensed cloud alone.
//
// With occupied on (and a planner whose map says free from occupied: cell_state()), the
// centres of the map's occupied cells in the ball that border a free cell and hold no point
// of the sensed cloud are given too: walls that were sensed once and have since left the
// cloud's window (keep_scans, keep_near_m) stay obstacles to the filters while they are near
// (a VLP-16 that flies past a wall at 5 m/s may not see it again for seconds), and where the
// cloud has the wall it alone stands for it. Centres rather than the faces towards free
// space: a face lies up to a cell in front of the surface, and in the paper cave's tight
// passages that margin kept the backup filter's barrier below 0 for minutes (session 16).
#ifndef CAVERN_CORE_UNKNOWN_SPACE_HPP
#define CAVERN_CORE_UNKNOWN_SPACE_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cavern {

struct UnknownFaces {
  double within_m = 0;       // ball radius around the vehicle (0 = off)
  double cell_m = 0.2;       // the map's leaf size; cells are [k cell, (k + 1) cell)
  double start_free_m = 1.0; // unknown faces this close to the start position are left out
  bool occupied = false;     // also the occupied cells (see above)
  // Plugin names of the filters that see the faces (empty: every filter); the others, the
  // planner and the metrics see the sensed cloud alone.
  std::vector<std::string> filters;
  bool for_filter(const std::string& plugin) const {
    if (filters.empty()) return true;
    for (const auto& f : filters)
      if (f == plugin) return true;
    return false;
  }
};

// cells(points, n, states): states[i] = the map's state of points[3i..3i+2]'s cell:
// CAVERN_CELL_UNKNOWN (0), CAVERN_CELL_FREE (1) or CAVERN_CELL_OCCUPIED (2). A map that only
// says known or not (known()) writes 1 for known.
using CellsFn = std::function<void(const double*, size_t, uint8_t*)>;

// covered(lo, hi): true if the box [lo, hi] holds a point of the sensed cloud.
using CoveredFn = std::function<bool(const double*, const double*)>;

// Centres of the faces between unknown and known cells, both with centres within within_m of
// centre, and with p.occupied the centres of the occupied cells there that have a free
// 6-neighbour and are not covered; ordered by cell then face (deterministic); 3 numbers per
// point. None when centre is not finite. covered may be empty (no cell is covered).
std::vector<double> unknown_faces(const UnknownFaces& p, const double* centre,
                                  const double* start, const CellsFn& cells,
                                  const CoveredFn& covered = {});

}  // namespace cavern

#endif  // CAVERN_CORE_UNKNOWN_SPACE_HPP
