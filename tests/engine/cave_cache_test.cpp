#include "core/cave_cache.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <set>
#include <thread>
#include <vector>

#include "cavegen/cavegen.hpp"
#include "test_util.hpp"

namespace cavern {
namespace {

// Runs started together on a cave not in the cache yet (a campaign's jobs on a new machine)
// generate it once: the others wait on the cache's lock and then read it. Every caller gets
// the same files, and they are the cave a lone generator writes.
TEST(CaveCache, RunsStartedTogetherOnAnUncachedCaveGenerateItOnce) {
  test::TempDir cache;
  setenv("CAVERN_CACHE_DIR", cache.path().c_str(), 1);
  constexpr int kRuns = 4;
  std::vector<CaveFiles> got(kRuns);
  std::atomic<int> failures{0};
  testing::internal::CaptureStderr();
  {
    std::vector<std::thread> runs;
    for (int i = 0; i < kRuns; ++i)
      runs.emplace_back([&, i] {
        try {
          got[size_t(i)] = ensure_cave("box_room", 3);
        } catch (const std::exception&) {
          ++failures;
        }
      });
    for (auto& r : runs) r.join();
  }
  const std::string err = testing::internal::GetCapturedStderr();
  unsetenv("CAVERN_CACHE_DIR");
  EXPECT_EQ(failures.load(), 0);
  size_t generated = 0;
  for (size_t at = err.find("generating cave"); at != std::string::npos;
       at = err.find("generating cave", at + 1))
    ++generated;
  EXPECT_EQ(generated, 1u) << err;
  for (const CaveFiles& f : got) {
    EXPECT_EQ(f.ply, got[0].ply);
    EXPECT_EQ(f.start, got[0].start);
  }
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(cache.path() / "caves"))
    names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"box_room-3-v1.ply", "box_room-3-v1.json",
                                          "box_room-3-v1.free", "box_room-3-v1.lock"}));
  test::TempDir alone;
  cavegen::generate("box_room", 3, alone / "c.ply");
  EXPECT_EQ(test::read_text(got[0].ply), test::read_text(alone / "c.ply"));
  EXPECT_EQ(test::read_text(got[0].free),
            test::read_text(cavegen::sidecar_path(alone / "c.ply", ".free")));
}

}  // namespace
}  // namespace cavern
