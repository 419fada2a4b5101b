#include "core/cave_cache.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cavegen/cavegen.hpp"
#include "core/errors.hpp"
#include "core/json_io.hpp"

namespace cavern {
namespace fs = std::filesystem;

// Bump when the generator's output changes, so stale cached caves are not reused.
constexpr int kCaveCacheVersion = 1;

namespace {

// An exclusive flock(2) on path, held for the object's life: runs started together on one
// uncached cave (a campaign's jobs, two shells) generate it once, the others wait for it.
class FileLock {
 public:
  explicit FileLock(const std::string& path)
      : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ < 0) throw RuntimeError(located(path, "", "cannot open the cave cache's lock file"));
    while (::flock(fd_, LOCK_EX) != 0)
      if (errno != EINTR) {
        ::close(fd_);
        throw RuntimeError(located(path, "", "cannot lock the cave cache's lock file"));
      }
  }
  ~FileLock() { ::close(fd_); }  // closing the last descriptor releases the lock
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

}  // namespace

std::string cave_cache_dir() {
  if (const char* d = std::getenv("CAVERN_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/cavern";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/cavern";
  return (fs::temp_directory_path() / "cavern-cache").string();
}

CaveFiles ensure_cave(const std::string& preset, int seed) {
  const fs::path dir = fs::path(cave_cache_dir()) / "caves";
  const std::string base =
      preset + "-" + std::to_string(seed) + "-v" + std::to_string(kCaveCacheVersion);
  CaveFiles f;
  f.ply = (dir / (base + ".ply")).string();
  f.json = cavegen::sidecar_path(f.ply, ".json");
  f.free = cavegen::sidecar_path(f.ply, ".free");
  auto cached = [&] {
    std::error_code ec;
    return fs::is_regular_file(f.ply, ec) && fs::is_regular_file(f.json, ec) &&
           fs::is_regular_file(f.free, ec);
  };
  if (!cached()) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw RuntimeError(located(dir.string(), "", "cannot create the cave cache folder"));
    const FileLock lock((dir / (base + ".lock")).string());
    if (!cached()) {  // another run may have generated it while this one waited
      std::fprintf(stderr, "cavern: generating cave '%s' seed %d into %s (cached for later runs)\n",
                   preset.c_str(), seed, f.ply.c_str());
      cavegen::generate(preset, static_cast<uint64_t>(seed), f.ply);
    }
  }
  Json side = read_json_file(f.json);
  if (side.contains("start") && side["start"].is_array() && side["start"].size() == 3)
    for (size_t i = 0; i < 3; ++i) f.start[i] = side["start"][i].get<double>();
  f.start_yaw_deg = side.value("start_yaw_deg", 0.0);
  return f;
}

}  // namespace cavern
