// Planner plugin `constant_velocity_mapped`: constant_velocity's command, and an OctoMap of
// every LIDAR scan (frontier_explorer's mapper, octo_map.hpp), which the planner ABI's
// known(), cell_state() and save_map() expose. It gives a scenario that flies a fixed command
// (the safety scenarios) a map, so that sensors.obstacles.unknown can show the filters the
// space not sensed yet and the map's walls (their `occupied` option) there too.
//
// Params (all optional): constant_velocity's (velocity_mps, yaw_rate_dps, start_s, stop_s)
// and frontier_explorer's map params (resolution_m, insert_max_range_m, miss_range_m,
// insert_policy, prob_hit, prob_miss; map_params.hpp), with the same defaults.
// diagnostics(): {"map": {"resolution_m","nodes","memory_bytes"},
//                 "mapping": {"policy","scans","rays_in","rays_traced","cpu_s","ms_per_scan",
//                             "max_ms_per_scan"}} (map_tally.hpp).
// Never reports done.
#ifndef CAVERN_PLUGINS_CONSTANT_VELOCITY_MAPPED_HPP
#define CAVERN_PLUGINS_CONSTANT_VELOCITY_MAPPED_HPP

#include <cavern/sdk.hpp>
#include <string>

#include "planners/constant_velocity/constant_velocity.hpp"
#include "planners/frontier_explorer/map_params.hpp"
#include "planners/frontier_explorer/map_tally.hpp"

namespace cavern::plugins {

class ConstantVelocityMapped {
 public:
  struct Params : ConstantVelocity::Params, explore::MapParams {};
  static const ParamTable<Params>& param_table() {
    static const ParamTable<Params> t = [] {
      auto e = ConstantVelocity::param_entries<Params>();
      const auto m = explore::map_param_entries<Params>();
      e.insert(e.end(), m.begin(), m.end());
      return ParamTable<Params>(std::move(e));
    }();
    return t;
  }
  ConstantVelocityMapped(const Params& p, const cavern_host* host) : command_(p, host), map_(p) {}

  void plan(const cavern_planner_input& in, cavern_planner_output& out) {
    if (in.new_scan) {
      tally_.add(map_.insert(*in.new_scan));
      map_.take_changed();  // no frontier tracker here: drop the change list
    }
    command_.plan(in, out);
  }
  void known(const double* pts, size_t n, uint8_t* out) const { map_.known(pts, n, out); }
  void cell_state(const double* pts, size_t n, uint8_t* out) const {
    map_.cell_state(pts, n, out);
  }
  void save_map(const std::string& path) const { map_.save(path); }
  std::string diagnostics() const {
    Json j = Json::object();
    tally_.diagnostics(map_, j);
    return j.dump();
  }

 private:
  ConstantVelocity command_;
  explore::OctoMapper map_;
  explore::MapTally tally_;
};

}  // namespace cavern::plugins

#endif
