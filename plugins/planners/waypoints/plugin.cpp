#include "waypoints.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_PLANNER, cavern::plugins::Waypoints, "waypoints", "1.0.0",
                       "straight segments between waypoints at a capped speed")
