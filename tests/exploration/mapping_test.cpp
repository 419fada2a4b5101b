// Insert policies against the plain insertPointCloud baseline, and the plugin adapter.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <set>

#include "exploration/synthetic_world.hpp"
#include "planners/constant_velocity_mapped/constant_velocity_mapped.hpp"
#include "planners/frontier_explorer/frontier_explorer.hpp"
#include "planners/frontier_explorer/frontiers.hpp"
#include "planners/frontier_explorer/octo_map.hpp"
#include "test_util.hpp"

namespace cavern::explore {
namespace {

using test::make_scan;

struct Sets {
  std::set<uint64_t> known, occupied, frontier;
};

Sets sets_of(const OctoMapper& m) {
  Sets s;
  for (const auto& [k, st] : m.known_cells()) {
    s.known.insert(pack(k));
    if (st == CellState::Occupied) s.occupied.insert(pack(k));
    if (Frontiers::is_frontier(m, k)) s.frontier.insert(pack(k));
  }
  return s;
}

size_t minus(const std::set<uint64_t>& a, const std::set<uint64_t>& b) {
  size_t n = 0;
  for (uint64_t k : a) n += b.count(k) ? 0 : 1;
  return n;
}

// Frontier cells of `a` with no frontier cell of `b` within two cells (0.4 m at 0.2 m).
size_t lost_frontiers(const std::set<uint64_t>& a, const std::set<uint64_t>& b) {
  size_t n = 0;
  for (uint64_t p : a) {
    const GridKey k = unpack(p);
    bool near = false;
    for (int x = -2; x <= 2 && !near; ++x)
      for (int y = -2; y <= 2 && !near; ++y)
        for (int z = -2; z <= 2 && !near; ++z) near = b.count(pack(k + GridKey{x, y, z})) != 0;
    n += near ? 0 : 1;
  }
  return n;
}

TEST(InsertPolicy, DedupKeepsOccupiedCellsAndFrontiersOfFull) {
  // A 16 x 10 x 4 m room scanned twice from two places, 28,800 rays a scan.
  const auto w = test::box_room({0, 0, 0}, {16, 10, 4});
  const auto s1 = make_scan(w, {3, 3, 1.7}, {3, 3, 1.7}, 1800);
  const auto s2 = make_scan(w, {9, 6, 2.2}, {9.5, 6, 2.2}, 1800);
  ASSERT_EQ(s1.points.size() / 3, 28800u);
  std::map<std::string, Sets> out;
  std::map<std::string, size_t> rays;
  for (std::string pol : {"full", "dedup", "early"}) {
    MapParams p;
    p.policy = pol;
    p.insert_max_range_m = 40;
    p.miss_range_m = 0;
    OctoMapper m(p);
    auto st = m.insert(s1.scan());
    rays[pol] = st.rays;
    m.insert(s2.scan());
    out[pol] = sets_of(m);
    std::printf("%-6s known %zu occupied %zu frontier %zu rays(scan 1) %zu cpu %.1f ms\n",
                pol.c_str(), out[pol].known.size(), out[pol].occupied.size(),
                out[pol].frontier.size(), st.rays, 1e3 * st.cpu_s);
  }
  const auto &full = out["full"], &dedup = out["dedup"], &early = out["early"];
  // Every endpoint voxel is kept: the same occupied cells.
  EXPECT_EQ(minus(full.occupied, dedup.occupied), 0u);
  // The second scan moves during the revolution: dedup uses per-point origins, full one mean
  // origin, so a few occupied cells may differ there; require 99.5 % agreement.
  EXPECT_LE(minus(dedup.occupied, full.occupied), full.occupied.size() / 200);
  // Known cells: dedup traces fewer rays, so it knows a (documented) near-subset.
  const size_t lost = minus(full.known, dedup.known), extra = minus(dedup.known, full.known);
  std::printf("dedup vs full: %zu known cells lost (%.3f %%), %zu extra\n", lost,
              100.0 * lost / full.known.size(), extra);
  EXPECT_LE(lost, full.known.size() * 15 / 1000);  // measured 1.07 %
  EXPECT_EQ(lost_frontiers(full.frontier, dedup.frontier), 0u);
  EXPECT_LT(rays["dedup"], rays["full"] / 3);
  const size_t lost_e = minus(dedup.known, early.known);
  std::printf("early vs dedup: %zu known cells lost (%.3f %%)\n", lost_e,
              100.0 * lost_e / dedup.known.size());
  // "early" is lossy (measured: 25 % of the known cells and many frontiers are lost): it is
  // kept for the benchmark only; its occupied cells are still the same.
  EXPECT_EQ(minus(dedup.occupied, early.occupied), 0u);
  EXPECT_GT(lost_e, 0u);
}

TEST(InsertPolicy, RangeCapAndMisses) {
  // A long tunnel open at the far end: returns beyond the cap add no occupied cell, misses
  // carve free space.
  const test::World w{{test::Box{{0, 0, 0}, {60, 4, 4}}}};
  const auto s = make_scan(w, {2, 2, 2}, {2, 2, 2}, 720, 100);
  MapParams p;
  p.insert_max_range_m = 10;
  p.miss_range_m = 5;
  OctoMapper m(p);
  m.insert(s.scan());
  EXPECT_EQ(m.state(m.key({1.0, 2, 2})), CellState::Free);
  EXPECT_EQ(m.state(m.key({11.0, 2, 2})), CellState::Free);     // on a capped ray... maybe
  EXPECT_EQ(m.state(m.key({13.0, 2, 2})), CellState::Unknown);  // beyond the cap
  EXPECT_EQ(m.state(m.key({20.0, 3.9, 2})), CellState::Unknown);
  EXPECT_EQ(m.state(m.key({5.0, 4.05, 2})), CellState::Occupied);
  EXPECT_TRUE(m.known({5.0, 2, 2}));
  EXPECT_FALSE(m.known({30, 2, 2}));
}

// load() reads back what save() wrote (the same cells and states), and refuses a file that is
// not a map or is of another resolution.
TEST(OctoMapper, SaveThenLoadGivesTheSameCells) {
  cavern::test::TempDir dir;
  OctoMapper m(MapParams{});
  for (int x = 0; x < 6; ++x)
    for (int y = 0; y < 4; ++y)
      m.set_cell({x, y, 0}, (x + y) % 3 ? CellState::Free : CellState::Occupied);
  const std::string path = dir / "m.bt";
  m.save(path);
  OctoMapper back(MapParams{});
  back.load(path);
  EXPECT_EQ(back.known_cells(), m.known_cells());
  EXPECT_EQ(back.state({7, 7, 7}), CellState::Unknown);
  MapParams coarse;
  coarse.resolution_m = 0.4;
  OctoMapper other(coarse);
  EXPECT_THROW(other.load(path), std::runtime_error);
  {
    std::ofstream f(dir / "not.bt");
    f << "hello\n";
  }
  EXPECT_THROW(back.load(dir / "not.bt"), std::runtime_error);
}

TEST(Plugin, AdapterPlansSavesAndReports) {
  using cavern::plugins::FrontierExplorer;
  auto params = FrontierExplorer::param_table().parse_text(R"({"insert_policy": "dedup"})");
  EXPECT_THROW(FrontierExplorer::param_table().parse_text(R"({"insert_policy": "x"})"), ParamError);
  EXPECT_THROW(FrontierExplorer::param_table().parse_text(R"({"resolution": 0.2})"), ParamError);
  EXPECT_THROW(FrontierExplorer::param_table().parse_text(R"({"max_speed_mps": -1})"), ParamError);
  FrontierExplorer fe(params, nullptr);
  const auto w = test::box_room({0, 0, 0}, {10, 6, 3});
  const auto s = make_scan(w, {2, 2, 1.5}, {2, 2, 1.5}, 720);
  cavern_scan sc = s.scan();
  cavern_planner_input in{};
  in.state.position[0] = 2;
  in.state.position[1] = 2;
  in.state.position[2] = 1.5;
  cavern_planner_output out{};
  for (int i = 0; i < 6; ++i) {
    in.t = 0.1 * i;
    in.new_scan = &sc;
    fe.plan(in, out);
  }
  EXPECT_EQ(out.done, 0);
  EXPECT_GT(std::hypot(out.v_des[0], out.v_des[1], out.v_des[2]), 0.1);
  EXPECT_LE(std::hypot(out.v_des[0], out.v_des[1], out.v_des[2]), 5.0 + 1e-9);
  double pts[6] = {2, 2, 1.5, 50, 50, 50};
  uint8_t k[2] = {9, 9};
  fe.known(pts, 2, k);
  EXPECT_EQ(k[0], 1);
  EXPECT_EQ(k[1], 0);
  cavern::test::TempDir dir;
  fe.save_map(dir / "map.bt");
  std::ifstream f(dir / "map.bt", std::ios::binary);
  std::string head;
  std::getline(f, head);
  EXPECT_NE(head.find("# Octomap OcTree binary file"), std::string::npos);
  auto j = nlohmann::json::parse(fe.diagnostics());
  EXPECT_EQ(j["mapping"]["scans"], 6);
  EXPECT_GE(j["replans"].get<int>(), 1);
  EXPECT_TRUE(j.contains("clusters"));
  EXPECT_LT(fe.diagnostics().size(), 20000u);
}

// constant_velocity_mapped: constant_velocity's params and command, frontier_explorer's map
// params and map, read through known() and cell_state(): the scan's origin is free, a cell on
// the wall it saw is occupied, and space behind the wall is unknown.
TEST(Plugin, ConstantVelocityMappedCommandsAndMaps) {
  using cavern::plugins::ConstantVelocityMapped;
  const auto& t = ConstantVelocityMapped::param_table();
  auto params = t.parse_text(R"({"velocity_mps": [1, 2, 0], "start_s": 0.2, "resolution_m": 0.2})");
  EXPECT_THROW(t.parse_text(R"({"insert_policy": "x"})"), ParamError);
  EXPECT_THROW(t.parse_text(R"({"velocity_mps": [1, 2]})"), ParamError);
  EXPECT_THROW(t.parse_text(R"({"frontier_neighbours": "faces"})"), ParamError);
  ConstantVelocityMapped cv(params, nullptr);
  const auto w = test::box_room({0, 0, 0}, {10, 6, 3});
  const auto s = make_scan(w, {2, 2, 1.5}, {2, 2, 1.5}, 720);
  cavern_scan sc = s.scan();
  cavern_planner_input in{};
  cavern_planner_output out{};
  in.t = 0.1;
  in.new_scan = &sc;
  cv.plan(in, out);
  EXPECT_EQ(out.v_des[0], 0.0);  // before start_s
  in.t = 0.3;
  in.new_scan = nullptr;
  cv.plan(in, out);
  EXPECT_EQ(out.v_des[0], 1.0);
  EXPECT_EQ(out.v_des[1], 2.0);
  EXPECT_EQ(out.done, 0);
  // the scan's return nearest (10, 2, 1.5), on the wall x = 10: its cell holds a hit
  size_t best = 0;
  for (size_t i = 0; i < sc.count; ++i)
    if (std::hypot(sc.points[3 * i] - 10, sc.points[3 * i + 1] - 2, sc.points[3 * i + 2] - 1.5) <
        std::hypot(sc.points[3 * best] - 10, sc.points[3 * best + 1] - 2,
                   sc.points[3 * best + 2] - 1.5))
      best = i;
  ASSERT_LT(std::hypot(sc.points[3 * best] - 10, sc.points[3 * best + 1] - 2), 0.2);
  const double pts[9] = {2, 2, 1.5, sc.points[3 * best], sc.points[3 * best + 1],
                         sc.points[3 * best + 2], 12, 2, 1.5};
  uint8_t k[3] = {9, 9, 9}, c[3] = {9, 9, 9};
  cv.known(pts, 3, k);
  cv.cell_state(pts, 3, c);
  EXPECT_EQ(k[0], 1);
  EXPECT_EQ(k[1], 1);
  EXPECT_EQ(k[2], 0);
  EXPECT_EQ(c[0], CAVERN_CELL_FREE);
  EXPECT_EQ(c[1], CAVERN_CELL_OCCUPIED);
  EXPECT_EQ(c[2], CAVERN_CELL_UNKNOWN);
  auto j = nlohmann::json::parse(cv.diagnostics());
  EXPECT_EQ(j["mapping"]["scans"], 1);
  EXPECT_GT(j["map"]["nodes"].get<int>(), 100);
}

}  // namespace
}  // namespace cavern::explore
