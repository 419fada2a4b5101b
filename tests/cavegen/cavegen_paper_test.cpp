// The paper preset (240 m x 460 m): slow (about a minute), labelled "slow".
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cavegen/cavegen.hpp"
#include "cavegen/mesh_check.hpp"

namespace cg = cavern::cavegen;
namespace fs = std::filesystem;

TEST(CavegenPaper, MeetsThePreset) {
  const fs::path d =
      fs::temp_directory_path() / ("cavern_cavegen_paper_" + std::to_string(::getpid()));
  fs::create_directories(d);
  const auto r = cg::generate("paper", 1, (d / "paper.ply").string());
  std::printf(
      "paper: %zu triangles, %zu vertices, %.1f MB, %.1f s, tunnels %.0f m, free %zu voxels\n",
      r.triangles, r.vertices, double(r.ply_bytes) / 1e6, r.seconds, r.tunnel_length_m,
      r.free_voxels);
  std::printf(
      "paper: slot width %.3f m, max slot clearance %.3f m, chamber %.2f m, tunnels >= %.2f m, "
      "height %.2f/%.2f/%.2f m\n",
      r.min_width_m, r.slot_max_clearance_m, r.max_width_m, r.min_tunnel_width_m, r.height_min_m,
      r.height_median_m, r.height_max_m);
  EXPECT_LE(r.triangles, 2000000u);
  EXPECT_GE(r.tunnel_length_m, 3000.0);
  EXPECT_GE(r.bbox_min[0], 0.0);
  EXPECT_GE(r.bbox_min[1], 0.0);
  EXPECT_LE(r.bbox_max[0], 240.0);
  EXPECT_LE(r.bbox_max[1], 460.0);
  EXPECT_GE(r.bbox_max[0] - r.bbox_min[0], 0.85 * 240);
  EXPECT_GE(r.bbox_max[1] - r.bbox_min[1], 0.85 * 460);
  EXPECT_LT(r.min_width_m, 0.9);
  EXPECT_GT(r.min_width_m, 0.55);
  EXPECT_LT(r.slot_max_clearance_m, 0.45);
  EXPECT_GE(r.max_width_m, 8.0);
  EXPECT_GT(r.height_median_m, 2.5);
  EXPECT_LT(r.height_median_m, 3.8);
  EXPECT_TRUE(r.entrance_to_exit);
  EXPECT_TRUE(r.passable_with_margin);
  EXPECT_GE(r.loops, 5u);
  EXPECT_GE(r.dead_ends, 10u);
  const auto m = cg::read_ply(r.ply_path);
  const auto e = cavetest::check_edges(m);
  EXPECT_EQ(e.not_two, 0u);
  EXPECT_EQ(e.same_dir, 0u);
  EXPECT_LT(cavetest::signed_volume(m), 0);
  const auto fg = cg::load_free_grid(r.free_path);
  std::vector<uint8_t> ok(fg.size());
  for (size_t n = 0; n < ok.size(); ++n) ok[n] = fg.free(n) ? 1 : 0;
  EXPECT_TRUE(cavetest::connected(fg, ok, r.start, r.exit));
  fs::remove_all(d);
}
