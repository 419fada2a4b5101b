// MapTally: the mapping figures that the planners owning an OctoMapper (frontier_explorer,
// constant_velocity_mapped) report in their diagnostics, counted and written in one place.
//   add(st, extra_cpu_s)  one scan: its InsertStats, plus CPU the planner spent on the
//                         scan's changes (frontier_explorer: the frontier update)
//   diagnostics(map, j)   sets j["map"] = {"resolution_m","nodes","memory_bytes"} and
//                         j["mapping"] = {"policy","scans","rays_in","rays_traced","cpu_s",
//                         "ms_per_scan","max_ms_per_scan"} (ms_per_scan is 0 before any scan)
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_MAP_TALLY_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_MAP_TALLY_HPP

#include <algorithm>
#include <cstddef>
#include <nlohmann/json.hpp>

#include "planners/frontier_explorer/octo_map.hpp"

namespace cavern::explore {

struct MapTally {
  size_t scans = 0;
  size_t rays_in = 0;      // returned points and misses
  size_t rays_traced = 0;  // rays the insert policy traced
  double cpu_s = 0;        // insertion plus extra_cpu_s, all scans
  double max_cpu_s = 0;    // the costliest scan

  void add(const InsertStats& st, double extra_cpu_s = 0) {
    ++scans;
    rays_in += st.points + st.misses;
    rays_traced += st.rays;
    const double c = st.cpu_s + extra_cpu_s;
    cpu_s += c;
    max_cpu_s = std::max(max_cpu_s, c);
  }

  void diagnostics(const OctoMapper& map, nlohmann::json& j) const {
    j["map"] = {{"resolution_m", map.resolution()},
                {"nodes", map.num_nodes()},
                {"memory_bytes", map.memory_bytes()}};
    j["mapping"] = {
        {"policy", map.params().policy},
        {"scans", scans},
        {"rays_in", rays_in},
        {"rays_traced", rays_traced},
        {"cpu_s", cpu_s},
        {"ms_per_scan", scans > 0 ? 1e3 * cpu_s / static_cast<double>(scans) : 0.0},
        {"max_ms_per_scan", 1e3 * max_cpu_s}};
  }
};

}  // namespace cavern::explore

#endif
