// Thin adapter: the `geofence` performance filter. Law and params: geofence.hpp.
#include "geofence.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_FILTER, cavern::filters::Geofence, "geofence", "1.0.0",
                       "performance filter (Singletary et al. 2020, §II-D): limits the approach "
                       "speed to the nearest sensed point, pushes out inside the soft margin")
