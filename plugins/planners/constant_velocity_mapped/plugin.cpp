#include "constant_velocity_mapped.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_PLANNER, cavern::plugins::ConstantVelocityMapped,
                       "constant_velocity_mapped", "1.0.0",
                       "a constant velocity command, with an OctoMap of every scan")
