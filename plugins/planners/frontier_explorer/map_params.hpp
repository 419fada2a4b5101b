// The OctoMap params of the planners that own a map (frontier_explorer,
// constant_velocity_mapped), declared once: their Params structs derive from MapParams and
// take these param-table entries.
//   resolution_m          [m]    > 0, default 0.2: OctoMap leaf size
//   insert_max_range_m    [m]    >= 0, default 20: longer returns carve free space up to this
//   miss_range_m          [m]    >= 0, default 10: rays without return carve free space this far
//   insert_policy                "full" | "dedup" | "early", default "dedup" (octo_map.hpp)
//   prob_hit, prob_miss          OctoMap sensor model, default 0.7 / 0.4
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_MAP_PARAMS_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_MAP_PARAMS_HPP

#include <cavern/params.hpp>
#include <vector>

#include "planners/frontier_explorer/octo_map.hpp"

namespace cavern::explore {

// P derives from MapParams; the key of MapParams::policy is "insert_policy".
template <class P>
std::vector<ParamEntry<P>> map_param_entries() {
  return {number("resolution_m", member_of<P>(&MapParams::resolution_m), "m", "OctoMap leaf size",
                 Range{0.02, 2, false, false}),
          number("insert_max_range_m", member_of<P>(&MapParams::insert_max_range_m), "m",
                 "returns beyond carve free space up to this range only (0 = no limit)",
                 non_negative()),
          number("miss_range_m", member_of<P>(&MapParams::miss_range_m), "m",
                 "rays without return carve free space this far (dedup/early; 0 = ignore)",
                 non_negative()),
          string("insert_policy", member_of<P>(&MapParams::policy),
                 "full = insertPointCloud of the whole scan; dedup = one ray per endpoint voxel; "
                 "early = dedup with rays stopped at cells already traced",
                 {"full", "dedup", "early"}),
          number("prob_hit", member_of<P>(&MapParams::prob_hit), "", "OctoMap hit probability",
                 Range{0.5, 1, true, true}),
          number("prob_miss", member_of<P>(&MapParams::prob_miss), "", "OctoMap miss probability",
                 Range{0, 0.5, true, true})};
}

}  // namespace cavern::explore

#endif
