#include "passthrough.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_FILTER, cavern::plugins::Passthrough, "passthrough", "1.0.0",
                       "no filtering: v_safe = v_in (the unsafe baseline)")
