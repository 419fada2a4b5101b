// Cave generator: determinism, watertightness, orientation, preset figures measured on the
// written mesh (independent ray casts and distances), free grid, connectivity, slots, errors,
// primitives and the committed assets.
#include "cavegen/cavegen.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "cavegen/mesh_check.hpp"
#include "core/errors.hpp"

namespace cg = cavern::cavegen;
namespace fs = std::filesystem;
using cavetest::TriGrid;
using cavetest::Vec3;

namespace {

fs::path tmp_dir(const std::string& name) {
  fs::path p =
      fs::temp_directory_path() / ("cavern_cavegen_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

Vec3 jv(const nlohmann::json& j) {
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

// The small cave, seed 1, generated once for the whole suite.
class SmallCave : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(tmp_dir("small"));
    result_ = new cg::Result(cg::generate("small", 1, (*dir_ / "small.ply").string()));
    mesh_ = new cg::Mesh(cg::read_ply(result_->ply_path));
    grid_ = new TriGrid(*mesh_);
    json_ = new nlohmann::json(read_json(result_->json_path));
    free_ = new cg::FreeGrid(cg::load_free_grid(result_->free_path));
  }
  static void TearDownTestSuite() {
    delete grid_;
    delete mesh_;
    delete result_;
    delete json_;
    delete free_;
    fs::remove_all(*dir_);
    delete dir_;
  }
  static fs::path* dir_;
  static cg::Result* result_;
  static cg::Mesh* mesh_;
  static TriGrid* grid_;
  static nlohmann::json* json_;
  static cg::FreeGrid* free_;
};
fs::path* SmallCave::dir_ = nullptr;
cg::Result* SmallCave::result_ = nullptr;
cg::Mesh* SmallCave::mesh_ = nullptr;
TriGrid* SmallCave::grid_ = nullptr;
nlohmann::json* SmallCave::json_ = nullptr;
cg::FreeGrid* SmallCave::free_ = nullptr;

double horizontal_width(const TriGrid& g, const Vec3& p, double nx, double ny) {
  const double l = std::hypot(nx, ny);
  return g.ray(p, {nx / l, ny / l, 0}, 100) + g.ray(p, {-nx / l, -ny / l, 0}, 100);
}

}  // namespace

TEST(CavegenApi, PresetsAndErrors) {
  const auto p = cg::presets();
  for (const char* n : {"paper", "small", "wall", "corridor", "box_room"})
    EXPECT_NE(std::find(p.begin(), p.end(), n), p.end()) << n;
  const fs::path d = tmp_dir("errors");
  EXPECT_THROW(cg::generate("no_such_preset", 1, (d / "x.ply").string()), cavern::InputError);
  EXPECT_THROW(cg::generate("box_room", 1, "/nonexistent_dir_cavern/x.ply"), cavern::InputError);
  EXPECT_EQ(cg::sidecar_path("a/b.ply", ".json"), "a/b.json");
  EXPECT_EQ(cg::sidecar_path("a/b", ".free"), "a/b.free");
  // A truncated or foreign free grid is a clear input error.
  std::ofstream(d / "bad.free") << "CAVERNFREE1";
  EXPECT_THROW(cg::load_free_grid((d / "bad.free").string()), cavern::InputError);
  EXPECT_THROW(cg::load_free_grid((d / "missing.free").string()), cavern::InputError);
  std::ofstream(d / "bad.ply") << "ply\nformat ascii 1.0\nend_header\n";
  EXPECT_THROW(cg::read_ply((d / "bad.ply").string()), cavern::InputError);
  fs::remove_all(d);
}

TEST_F(SmallCave, DeterministicAcrossRunsAndThreadCounts) {
  const fs::path d = tmp_dir("det");
  const auto again = cg::generate("small", 1, (d / "a.ply").string());
  cg::Result one_thread;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one_thread = cg::generate("small", 1, (d / "b.ply").string());
  }
  const auto other = cg::generate("small", 2, (d / "c.ply").string());
  const std::string ref = cavetest::read_bytes(result_->ply_path);
  EXPECT_EQ(cavetest::read_bytes(again.ply_path), ref);
  EXPECT_EQ(cavetest::read_bytes(one_thread.ply_path), ref);
  EXPECT_NE(cavetest::read_bytes(other.ply_path), ref);
  EXPECT_EQ(cavetest::read_bytes(again.free_path), cavetest::read_bytes(result_->free_path));
  EXPECT_EQ(cavetest::read_bytes(one_thread.free_path), cavetest::read_bytes(result_->free_path));
  // The sidecars differ only in the file names they mention.
  auto j1 = read_json(again.json_path), j2 = read_json(result_->json_path);
  j1.erase("mesh");
  j2.erase("mesh");
  j1["free"].erase("file");
  j2["free"].erase("file");
  EXPECT_EQ(j1, j2);
  fs::remove_all(d);
}

TEST_F(SmallCave, SizeAndSpeedBudget) {
  EXPECT_LT(result_->triangles, 150000u);
  EXPECT_GT(result_->triangles, 10000u);
  EXPECT_LT(result_->seconds, 20.0);  // ~3-5 s on the project machine; generous for CI
  EXPECT_EQ(mesh_->triangle_count(), result_->triangles);
  std::printf("small: %zu triangles, %zu vertices, %.2f MB, %.2f s\n", result_->triangles,
              result_->vertices, double(result_->ply_bytes) / 1e6, result_->seconds);
}

TEST_F(SmallCave, WatertightAndConsistentlyOriented) {
  const auto r = cavetest::check_edges(*mesh_);
  EXPECT_GT(r.edges, 0u);
  EXPECT_EQ(r.not_two, 0u);
  EXPECT_EQ(r.same_dir, 0u);
}

TEST_F(SmallCave, NormalsPointIntoFreeSpace) {
  // Closed surface around the free space with normals inward: negative signed volume close to
  // the free volume; and just in front of each sampled triangle lies free space (ray parity).
  const double vol = cavetest::signed_volume(*mesh_);
  EXPECT_LT(vol, 0);
  std::mt19937 rng(7);
  int agree = 0, total = 0;
  for (int s = 0; s < 300; ++s) {
    const size_t t = rng() % grid_->triangles();
    const Vec3 c = grid_->centroid(t), n = grid_->normal(t);
    const bool front = grid_->inside({c[0] + 0.03 * n[0], c[1] + 0.03 * n[1], c[2] + 0.03 * n[2]});
    const bool back = grid_->inside({c[0] - 0.03 * n[0], c[1] - 0.03 * n[1], c[2] - 0.03 * n[2]});
    agree += (front && !back) ? 1 : 0;
    ++total;
  }
  EXPECT_GE(agree, total * 97 / 100) << agree << " of " << total;
}

TEST_F(SmallCave, FootprintAndHeight) {
  const auto& bb = *json_;
  const double sx = bb["footprint"]["size"][0], sy = bb["footprint"]["size"][1];
  EXPECT_DOUBLE_EQ(sx, 60.0);
  EXPECT_DOUBLE_EQ(sy, 40.0);
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (size_t i = 0; i < mesh_->vertex_count(); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], mesh_->xyz[3 * i + size_t(a)]);
      hi[a] = std::max(hi[a], mesh_->xyz[3 * i + size_t(a)]);
    }
  EXPECT_GE(lo[0], 0.0f);
  EXPECT_GE(lo[1], 0.0f);
  EXPECT_LE(hi[0], 60.0f);
  EXPECT_LE(hi[1], 40.0f);
  EXPECT_GE(hi[0] - lo[0], 0.85 * 60);
  EXPECT_GE(hi[1] - lo[1], 0.75 * 40);
  EXPECT_GT(hi[2] - lo[2], 3.6f) << "floor and ceiling vary (not an extruded map)";
  // Height: vertical extent through free voxels, median about 3 m.
  const auto centres = free_->free_centres();
  ASSERT_GT(centres.size(), 1000u);
  std::vector<double> h;
  for (size_t i = 0; i < centres.size(); i += centres.size() / 600) {
    const Vec3& p = centres[i];
    h.push_back(grid_->ray(p, {0, 0, 1}, 20) + grid_->ray(p, {0, 0, -1}, 20));
  }
  std::sort(h.begin(), h.end());
  const double median = h[h.size() / 2];
  EXPECT_GT(median, 2.5);
  EXPECT_LT(median, 3.8);
  std::printf("measured height: median %.2f m, 10%% %.2f, 90%% %.2f\n", median, h[h.size() / 10],
              h[h.size() * 9 / 10]);
}

TEST_F(SmallCave, SlotsExistAndBlockTheVehicleWithMargin) {
  const auto& slots = (*json_)["slots"];
  ASSERT_GE(slots.size(), 2u);
  double min_w = 1e9;
  for (const auto& s : slots) {
    const Vec3 a = jv(s["a"]), b = jv(s["b"]);
    const double ux = b[0] - a[0], uy = b[1] - a[1], ul = std::hypot(ux, uy);
    const double nx = -uy / ul, ny = ux / ul;
    for (double t : {0.0, 0.5, 1.0}) {
      const Vec3 p{a[0] + ux * t, a[1] + uy * t, a[2]};
      EXPECT_TRUE(grid_->inside(p)) << "slot axis point is in free space";
      const double w = horizontal_width(*grid_, p, nx, ny);
      min_w = std::min(min_w, w);
      EXPECT_GT(w, 0.55) << s.dump();
      EXPECT_LT(w, 0.9) << s.dump();
    }
    // Mid cross-section: no point is 0.45 m (radius 0.25 + margin 0.2) from the walls. The
    // section is bounded by the floor/ceiling above and below the axis and, at each height, by
    // the two walls.
    const Vec3 m{0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), a[2]};
    const double up = grid_->ray(m, {0, 0, 1}, 10), down = grid_->ray(m, {0, 0, -1}, 10);
    EXPECT_GT(up + down, 1.5) << s.dump();
    double cmax = 0;
    for (double z = m[2] - down + 0.02; z < m[2] + up; z += 0.1) {
      const Vec3 c{m[0], m[1], z};
      const double r1 = grid_->ray(c, {nx, ny, 0}, 3), r2 = grid_->ray(c, {-nx, -ny, 0}, 3);
      if (r1 >= 3 || r2 >= 3) continue;
      for (double o = -r2 + 0.01; o < r1; o += 0.04)
        cmax = std::max(cmax, grid_->distance({c[0] + nx * o, c[1] + ny * o, z}, 1.0));
    }
    EXPECT_GT(cmax, 0.2) << "the slot is open";
    EXPECT_LT(cmax, 0.45) << "a 0.45 m sphere fits through slot " << s.dump();
  }
  EXPECT_LT(min_w, 0.85);
  std::printf("narrowest slot: %.3f m\n", min_w);
}

TEST_F(SmallCave, ChamberOfEightMetres) {
  const auto& ch = (*json_)["chambers"];
  ASSERT_GE(ch.size(), 1u);
  double best = 0;
  for (const auto& c : ch) {
    const Vec3 p = jv(c["centre"]);
    double wmin = 1e9;
    for (int a = 0; a < 16; ++a) {
      const double th = a * M_PI / 16;
      wmin = std::min(wmin, horizontal_width(*grid_, p, std::cos(th), std::sin(th)));
    }
    best = std::max(best, wmin);
  }
  EXPECT_GE(best, 8.0);
  std::printf("widest chamber (min chord): %.2f m\n", best);
}

TEST_F(SmallCave, FreeGridMatchesMeshAndConnectsEntranceToExit) {
  EXPECT_EQ(free_->count(), (*json_)["free"]["count"].get<size_t>());
  EXPECT_DOUBLE_EQ(free_->voxel, 0.25);
  // Free voxels are inside the mesh and at least 0.25 m from it (sampled).
  const auto centres = free_->free_centres();
  for (size_t i = 0; i < centres.size(); i += centres.size() / 300) {
    EXPECT_TRUE(grid_->inside(centres[i]));
    EXPECT_GE(grid_->distance(centres[i], 1.0), 0.25 - 0.06);
  }
  const Vec3 start = jv((*json_)["start"]), exit = jv((*json_)["exit"]);
  EXPECT_TRUE(grid_->inside(start));
  EXPECT_TRUE(free_->free_at(start));
  std::vector<uint8_t> ok(free_->size());
  for (size_t n = 0; n < ok.size(); ++n) ok[n] = free_->free(n) ? 1 : 0;
  EXPECT_TRUE(cavetest::connected(*free_, ok, start, exit));
  // With the hard margin too: voxels at least 0.45 m from the mesh still connect.
  for (size_t n = 0; n < ok.size(); ++n) {
    if (!ok[n]) continue;
    const uint32_t i = uint32_t(n % free_->nx), j = uint32_t((n / free_->nx) % free_->ny),
                   k = uint32_t(n / (size_t(free_->nx) * free_->ny));
    ok[n] = grid_->distance(free_->centre(i, j, k), 0.46) >= 0.45 ? 1 : 0;
  }
  EXPECT_TRUE(cavetest::connected(*free_, ok, start, exit));
  EXPECT_TRUE((*json_)["measured"]["entrance_to_exit"].get<bool>());
  EXPECT_TRUE((*json_)["measured"]["passable_with_margin_0_45"].get<bool>());
}

TEST_F(SmallCave, NetworkCharacter) {
  const auto& c = (*json_)["counts"];
  EXPECT_GE(c["loops"].get<int>(), 1);
  EXPECT_GE(c["dead_ends"].get<int>(), 2);
  EXPECT_GE(c["pockets"].get<int>(), 1);
  EXPECT_GE(c["rocks"].get<int>(), 5);
  EXPECT_GE(c["chambers"].get<int>(), 1);
  EXPECT_GT((*json_)["tunnel_length_m"].get<double>(), 150.0);
}

TEST(CavegenPrimitives, BoxRoomCorridorWall) {
  const fs::path d = tmp_dir("prims");
  for (const char* name : {"box_room", "corridor", "wall"}) {
    const auto r = cg::generate(name, 1, (d / (std::string(name) + ".ply")).string());
    const auto m = cg::read_ply(r.ply_path);
    const auto e = cavetest::check_edges(m);
    EXPECT_EQ(e.not_two, 0u) << name;
    EXPECT_EQ(e.same_dir, 0u) << name;
    EXPECT_LT(cavetest::signed_volume(m), 0) << name;
    EXPECT_LT(r.triangles, 60000u) << name;
    const TriGrid g(m);
    const Vec3 o{0, 0, 1.5};
    EXPECT_TRUE(g.inside(o)) << name;
    const double up = g.ray(o, {0, 0, 1}, 50), down = g.ray(o, {0, 0, -1}, 50);
    EXPECT_NEAR(down, 1.5, 0.05) << name << ": floor at z = 0";
    if (std::string(name) == "box_room") {
      EXPECT_NEAR(up + down, 3.0, 0.05);
      EXPECT_NEAR(horizontal_width(g, o, 1, 0), 10.0, 0.05);
      EXPECT_NEAR(horizontal_width(g, o, 0, 1), 10.0, 0.05);
      // Every normal points towards the room's inside.
      size_t inward = 0;
      for (size_t t = 0; t < g.triangles(); ++t) {
        const Vec3 c = g.centroid(t), n = g.normal(t);
        inward += (n[0] * -c[0] + n[1] * -c[1] + n[2] * (1.5 - c[2])) > 0 ? 1 : 0;
      }
      EXPECT_EQ(inward, g.triangles());
    } else if (std::string(name) == "corridor") {
      EXPECT_NEAR(up + down, 3.0, 0.05);
      EXPECT_NEAR(horizontal_width(g, o, 0, 1), 2.0, 0.05);
      EXPECT_NEAR(g.ray(o, {1, 0, 0}, 100), 45.0, 0.05);
    } else {
      EXPECT_NEAR(g.ray(o, {1, 0, 0}, 100), 10.0, 0.05) << "wall 10 m ahead";
    }
  }
  fs::remove_all(d);
}

TEST(CavegenAssets, CommittedPrimitivesAreValid) {
  const fs::path dir = fs::path(CAVERN_SOURCE_DIR) / "assets" / "worlds";
  uintmax_t total = 0;
  for (const char* name : {"wall", "corridor", "box_room"}) {
    const fs::path p = dir / (std::string(name) + ".ply");
    ASSERT_TRUE(fs::exists(p)) << p;
    total += fs::file_size(p);
    const auto m = cg::read_ply(p.string());
    EXPECT_EQ(cavetest::check_edges(m).not_two, 0u) << name;
    EXPECT_LT(cavetest::signed_volume(m), 0) << name;
    EXPECT_TRUE(fs::exists(dir / (std::string(name) + ".json")));
    EXPECT_NO_THROW(cg::load_free_grid((dir / (std::string(name) + ".free")).string()));
    total += fs::file_size(dir / (std::string(name) + ".free"));
  }
  // The OBJ copy has the same vertices and faces as box_room.ply.
  const auto m = cg::read_ply((dir / "box_room.ply").string());
  std::ifstream obj(dir / "box_room.obj");
  ASSERT_TRUE(obj.good());
  size_t v = 0, f = 0;
  for (std::string line; std::getline(obj, line);) {
    v += line.rfind("v ", 0) == 0 ? 1 : 0;
    f += line.rfind("f ", 0) == 0 ? 1 : 0;
  }
  EXPECT_EQ(v, m.vertex_count());
  EXPECT_EQ(f, m.triangle_count());
  total += fs::file_size(dir / "box_room.obj");
  EXPECT_LT(total, 5u * 1000 * 1000);
}
