// Backup plugin `stop_hover` (stop_hover.hpp documents the policy, h_b and params).
#include "stop_hover.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_BACKUP, cavern::plugins::StopHover, "stop_hover", "1.1.0",
                       "stop and hover: v_b = 0 (or, with retreat_distance_m, back away from the "
                       "nearest sensed point); h_b >= 0 when slow, level and not rotating")
