// Thin adapter: the `cbf_qp` baseline filter. Problem, solver and params: cbf_qp.hpp.
#include "cbf_qp.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_FILTER, cavern::filters::CbfQp, "cbf_qp", "1.0.0",
                       "velocity-level CBF QP over the k nearest sensed points, exact "
                       "active-set enumeration (baseline)")
