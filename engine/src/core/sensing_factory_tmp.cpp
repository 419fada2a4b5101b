// Temporary until the world module lands: every scenario runs without a world.
#include "core/errors.hpp"
#include "core/sensing_null.hpp"

namespace cavern {
std::unique_ptr<Sensing> make_sensing(const Scenario& sc, double, int) {
  if (sc.world.present)
    throw InputError(located(sc.file, "/world", "worlds are not supported yet"));
  return make_null_sensing();
}
}  // namespace cavern
