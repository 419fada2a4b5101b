// Vehicle plugin `quadrotor16`: Quadrotor16Model registered as it is; the SDK adapts it to the
// cavern ABI. The model, its parameters and every sign decision are documented in
// quadrotor16_model.hpp.
#include <cavern/sdk.hpp>

#include "quadrotor16_model.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_VEHICLE, cavern::plugins::Quadrotor16Model, "quadrotor16",
                       "1.1.0",
                       "16-state quadrotor with DC-motor voltage inputs and cascade PD velocity "
                       "control (Singletary et al. 2020, Eq. 13-21)")
