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
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore {

// The order (indices into pts) in which an open path from start visits every point once.
// Deterministic: ties go to the lower index, moves are tried in a fixed order.
std::vector<size_t> open_tour(const Vec3& start, const std::vector<Vec3>& pts);

// The length of the open path from start through pts in that order.
double open_tour_length(const Vec3& start, const std::vector<Vec3>& pts,
                        const std::vector<size_t>& order);

}  // namespace cavern::explore

#endif
