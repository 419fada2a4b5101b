#ifndef CAVERN_CORE_SENSING_NULL_HPP
#define CAVERN_CORE_SENSING_NULL_HPP

#include <memory>

#include "core/sensing.hpp"

namespace cavern {
// Sensing for a scenario with no world: no scans, an empty cloud, no ground truth.
std::unique_ptr<Sensing> make_null_sensing();
}  // namespace cavern

#endif
