// Thin adapter: the `gatekeeper` baseline filter. Scheme and params: gatekeeper.hpp.
#include "gatekeeper.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_FILTER, cavern::filters::Gatekeeper, "gatekeeper", "1.0.0",
                       "commit a nominal-then-backup trajectory only if it is safe, else keep "
                       "following the committed one (baseline)")
