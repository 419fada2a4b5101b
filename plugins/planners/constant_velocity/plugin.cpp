#include "constant_velocity.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_PLANNER, cavern::plugins::ConstantVelocity, "constant_velocity",
                       "1.0.0", "a constant velocity command (e.g. straight at a wall)")
