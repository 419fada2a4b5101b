// Generated caves are made on first use and cached, never committed (DESIGN.md §Layout).
#ifndef CAVERN_CORE_CAVE_CACHE_HPP
#define CAVERN_CORE_CAVE_CACHE_HPP

#include <array>
#include <string>

namespace cavern {

struct CaveFiles {
  std::string ply, free, json;
  std::array<double, 3> start{0, 0, 1.5};
  double start_yaw_deg = 0;
};

// The cache folder: $CAVERN_CACHE_DIR, else $XDG_CACHE_HOME/cavern, else ~/.cache/cavern.
std::string cave_cache_dir();

// The cave <preset>-<seed> in the cache, generated (deterministically) if it is not there.
CaveFiles ensure_cave(const std::string& preset, int seed);

}  // namespace cavern

#endif
