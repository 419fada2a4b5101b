// Vehicle plugin `point_mass`: PointMassModel (point_mass_model.hpp, which documents the model
// and its params) registered as it is; the SDK adapts it to the cavern ABI.
#include <cavern/sdk.hpp>

#include "point_mass_model.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_VEHICLE, cavern::plugins::PointMassModel, "point_mass", "1.0.0",
                       "point mass with a first-order velocity response (fast tests)")
