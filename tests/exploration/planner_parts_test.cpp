// Unit tests of the frontier explorer's parts: frontiers on hand-built octrees, A* on mazes,
// clearance, the spline and the carrot, replanning triggers.
#include <gtest/gtest.h>

#include <iostream>
#include <limits>
#include <map>
#include <queue>
#include <random>
#include <set>
#include <unordered_set>

#include "planners/frontier_explorer/astar.hpp"
#include "planners/frontier_explorer/explorer.hpp"
#include "planners/frontier_explorer/frontiers.hpp"
#include "planners/frontier_explorer/octo_map.hpp"
#include "planners/frontier_explorer/spline.hpp"
#include "planners/frontier_explorer/tour.hpp"

namespace cavern::explore {
namespace {

MapParams map_params(double res = 0.2) {
  MapParams p;
  p.resolution_m = res;
  return p;
}

std::vector<GridKey> all_known(const OctoMapper& m) {
  std::vector<GridKey> v;
  for (const auto& [k, s] : m.known_cells()) v.push_back(k);
  return v;
}

std::set<uint64_t> packed(const std::vector<GridKey>& v) {
  std::set<uint64_t> s;
  for (const auto& k : v) s.insert(pack(k));
  return s;
}

TEST(Frontiers, FreeCubeOnAnOccupiedFloor) {
  OctoMapper m(map_params());
  // a 5x5x5 block of free cells at keys [0, 5)^3 with an occupied floor layer below it
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 5; ++y) {
      m.set_cell({x, y, -1}, CellState::Occupied);
      for (int z = 0; z < 5; ++z) m.set_cell({x, y, z}, CellState::Free);
    }
  Frontiers f;
  f.update(m, m.take_changed());
  // frontier: free cells on the sides or the top (the floor side is known)
  std::set<uint64_t> expect;
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 5; ++z)
        if (x == 0 || x == 4 || y == 0 || y == 4 || z == 4) expect.insert(pack({x, y, z}));
  EXPECT_EQ(expect.size(), 125u - 36u);
  EXPECT_EQ(packed(f.cells()), expect);
  EXPECT_FALSE(f.contains({2, 2, 0}));  // above the floor, surrounded by known cells
  EXPECT_TRUE(f.contains({2, 2, 4}));
  EXPECT_FALSE(Frontiers::is_frontier(m, {2, 2, -1}));  // occupied is never a frontier

  // Learn the layer above: the old top is no longer a frontier, the new layer is.
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 5; ++y) m.set_cell({x, y, 5}, CellState::Occupied);
  f.update(m, m.take_changed());
  EXPECT_FALSE(f.contains({2, 2, 4}));
  EXPECT_TRUE(f.contains({0, 2, 4}));  // still borders unknown on its side
  // The incremental result equals a full recomputation.
  std::set<uint64_t> full;
  for (const auto& k : all_known(m))
    if (Frontiers::is_frontier(m, k)) full.insert(pack(k));
  EXPECT_EQ(packed(f.cells()), full);
}

// horizontal frontiers: on the same block, the top layer's cells are frontiers only through
// their sides (their unknown neighbour above no longer counts), the side cells still are.
TEST(Frontiers, HorizontalOnlyIgnoresUnknownAboveAndBelow) {
  OctoMapper m(map_params());
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 5; ++z) m.set_cell({x, y, z}, CellState::Free);  // no floor: unknown below
  Frontiers faces, hz(true);
  const auto changed = m.take_changed();
  faces.update(m, changed);
  hz.update(m, changed);
  std::set<uint64_t> expect_faces, expect_hz;
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 5; ++z) {
        const bool side = x == 0 || x == 4 || y == 0 || y == 4;
        if (side || z == 0 || z == 4) expect_faces.insert(pack({x, y, z}));
        if (side) expect_hz.insert(pack({x, y, z}));
      }
  EXPECT_EQ(packed(faces.cells()), expect_faces);
  EXPECT_EQ(packed(hz.cells()), expect_hz);
  EXPECT_EQ(expect_hz.size(), 125u - 45u);
  EXPECT_TRUE(faces.contains({2, 2, 4}));
  EXPECT_FALSE(hz.contains({2, 2, 4}));
  EXPECT_FALSE(hz.contains({2, 2, 0}));
  EXPECT_TRUE(hz.contains({0, 2, 2}));
  EXPECT_TRUE(Frontiers::is_frontier(m, {2, 2, 4}));
  EXPECT_FALSE(Frontiers::is_frontier(m, {2, 2, 4}, true));
}

// Two 3 x 3 patches of free cells (all frontiers) 8 m apart, with their frontier set.
struct TwoPatches {
  OctoMapper m{map_params()};
  Frontiers f;
  TwoPatches() {
    for (int x = 0; x < 3; ++x)
      for (int y = 0; y < 3; ++y) {
        m.set_cell({x, y, 0}, CellState::Free);
        m.set_cell({x + 40, y, 0}, CellState::Free);
      }
    f.update(m, m.take_changed());
  }
};

TEST(Frontiers, ClustersSeparateRegions) {
  TwoPatches two;
  const OctoMapper& m = two.m;
  const Frontiers& f = two.f;
  auto c = f.clusters(m, {1.5, 1});
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].size, 9u);
  EXPECT_EQ(c[1].size, 9u);
  EXPECT_NEAR(c[0].centroid[0], 0.3, 1e-9);
  EXPECT_NEAR(c[1].centroid[0], 8.3, 1e-9);
  EXPECT_EQ(c[0].target, (GridKey{1, 1, 0}));
  EXPECT_TRUE(f.clusters(m, {1.5, 10}).empty());  // min size drops both
  // A long frontier row is cut into pieces of at most the cluster radius.
  OctoMapper row(map_params());
  for (int x = 0; x < 50; ++x) row.set_cell({x, 0, 0}, CellState::Free);
  Frontiers fr;
  fr.update(row, row.take_changed());
  auto rc = fr.clusters(row, {1.0, 1});
  EXPECT_EQ(rc.size(), 9u);  // 10 m of row in pieces of 6 cells (1 m radius from the seed)
  size_t total = 0;
  for (const auto& c2 : rc) total += c2.size;
  EXPECT_EQ(total, 50u);
}

// Excluded cells (the explorer's dead frontiers) neither seed nor join a cluster; the rest
// cluster as if the excluded ones were not frontiers.
TEST(Frontiers, ExcludedCellsAreLeftOutOfTheClusters) {
  TwoPatches two;
  const OctoMapper& m = two.m;
  const Frontiers& f = two.f;
  std::unordered_set<uint64_t, PackedHash> dead;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y) dead.insert(pack({x, y, 0}));
  auto c = f.clusters(m, {1.5, 1}, &dead);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].size, 9u);
  EXPECT_NEAR(c[0].centroid[0], 8.3, 1e-9);
  // half of the other region too: what is left is one cluster of the other cells
  for (int y = 0; y < 2; ++y) dead.insert(pack({40, y, 0}));
  dead.insert(pack({99, 99, 99}));  // not a frontier: ignored
  c = f.clusters(m, {1.5, 1}, &dead);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].size, 7u);
  for (const GridKey& k : c[0].members) EXPECT_EQ(dead.count(pack(k)), 0u);
  EXPECT_EQ(f.size(), 18u) << "the frontier set itself is unchanged";
  EXPECT_EQ(f.clusters(m, {1.5, 1}).size(), 2u);
}

// A one-layer maze of free cells between occupied layers.
struct Maze {
  HashGrid g{0.2};
  int nx, ny;
  Maze(int x, int y, const std::vector<std::string>& rows) : nx(x), ny(y) {
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j) {
        g.set({i, j, -1}, CellState::Occupied);
        g.set({i, j, 1}, CellState::Occupied);
        const char c = rows[static_cast<size_t>(ny - 1 - j)][static_cast<size_t>(i)];
        g.set({i, j, 0}, c == '#' ? CellState::Occupied : CellState::Free);
      }
  }
  // Dijkstra over free cells with 8-connected moves in the layer (= 26 in this layer).
  double shortest(GridKey a, GridKey b) const {
    std::map<uint64_t, double> d;
    using E = std::pair<double, uint64_t>;
    std::priority_queue<E, std::vector<E>, std::greater<E>> q;
    d[pack(a)] = 0;
    q.push({0, pack(a)});
    while (!q.empty()) {
      auto [dd, p] = q.top();
      q.pop();
      if (dd > d[p]) continue;
      GridKey k = unpack(p);
      if (k == b) return dd;
      for (const auto& n : all_neighbours()) {
        GridKey m = k + n;
        if (g.state(m) != CellState::Free) continue;
        double nd = dd + 0.2 * std::sqrt(double(n.x * n.x + n.y * n.y + n.z * n.z));
        auto it = d.find(pack(m));
        if (it == d.end() || nd < it->second) {
          d[pack(m)] = nd;
          q.push({nd, pack(m)});
        }
      }
    }
    return -1;
  }
};

const std::vector<std::string> kMaze = {
    "..........",  //
    ".########.",  //
    ".#......#.",  //
    ".#.####.#.",  //
    ".#.#..#.#.",  //
    ".#.#.##.#.",  //
    ".#.#....#.",  //
    ".#.######.",  //
    ".#........",  //
    ".#########",
};

// A* in the maze: the cell itself must be free, no unknown cells allowed anywhere.
AStarParams maze_params() {
  AStarParams p;
  p.clearance_m = 0.05;
  p.start_clearance_m = 0.05;
  p.start_relax_m = 0;
  p.goal_relax_m = 0;
  return p;
}

// view_gain: unknown cells count until a ray's first occupied cell, free and occupied cells
// never count, and only what the +-10 deg fan reaches does.
TEST(ViewGain, CountsUnknownCellsUpToTheFirstWall) {
  const Vec3 from{0.1, 0.1, 0.1};  // the centre of cell (0, 0, 0)
  HashGrid open(0.2);
  const size_t all = view_gain(open, from, 5.0), near = view_gain(open, from, 2.5);
  // 96 rays of 25 cells each, shared near the origin
  EXPECT_GT(all, 1500u);
  EXPECT_LE(all, 96u * 26u);
  EXPECT_LT(near, all / 2);
  // a wall at x = 1 m: the rays towards +x stop there (those within about 10 deg of +-y pass it
  // within 5 m), those towards -x see as before
  HashGrid wall(0.2);
  for (int y = -30; y <= 30; ++y)
    for (int z = -10; z <= 10; ++z) wall.set({5, y, z}, CellState::Occupied);
  const size_t walled = view_gain(wall, from, 5.0);
  EXPECT_LT(walled, all * 7 / 10);
  EXPECT_GT(walled, all / 2);
  // the same wall one cell further on lets more through
  HashGrid wall2(0.2);
  for (int y = -30; y <= 30; ++y)
    for (int z = -10; z <= 10; ++z) wall2.set({6, y, z}, CellState::Occupied);
  EXPECT_GT(view_gain(wall2, from, 5.0), walled);
  // all known free within the range: nothing to gain
  HashGrid known(0.2);
  for (int x = -27; x <= 27; ++x)
    for (int y = -27; y <= 27; ++y)
      for (int z = -10; z <= 10; ++z) known.set({x, y, z}, CellState::Free);
  EXPECT_EQ(view_gain(known, from, 5.0), 0u);
  // unknown only 2 m and more above: out of the +-10 deg fan within 5 m (5 sin 10 deg = 0.87 m)
  HashGrid ceiling(0.2);
  for (int x = -27; x <= 27; ++x)
    for (int y = -27; y <= 27; ++y)
      for (int z = -10; z < 10; ++z) ceiling.set({x, y, z}, CellState::Free);
  EXPECT_EQ(view_gain(ceiling, from, 5.0), 0u);
  ceiling.set({10, 0, 2}, CellState::Unknown);  // 2.0-2.2 m ahead, 0.45 m up: the +10 deg ray
  EXPECT_EQ(view_gain(ceiling, from, 5.0), 1u);
}

// free_run: the ray ends at the last sample before the first cell that is not known free,
// occupied or unknown alike; the start cell is not looked at.
TEST(StopRay, FreeRunEndsBeforeTheFirstCellNotKnownFree) {
  const Vec3 from{0.15, 0.1, 0.1};  // in cell (0, 0, 0); samples at x = 0.25, 0.35, ...
  const Vec3 ex{1, 0, 0};
  HashGrid g(0.2);
  for (int x = 1; x < 25; ++x) g.set({x, 0, 0}, CellState::Free);  // free to x = 5 m
  // unknown from 5 m on: the sample at x = 5.05 m (s = 4.9) is the first in cell 25
  EXPECT_NEAR(free_run(g, from, ex, 10.0), 4.8, 1e-9);
  EXPECT_NEAR(free_run(g, from, ex, 3.0), 3.0, 1e-9);  // nothing within the range
  g.set({25, 0, 0}, CellState::Occupied);
  EXPECT_NEAR(free_run(g, from, ex, 10.0), 4.8, 1e-9);
  g.set({12, 0, 0}, CellState::Unknown);  // a cell never seen half way counts as much as a wall
  EXPECT_NEAR(free_run(g, from, ex, 10.0), 2.2, 1e-9);
  EXPECT_NEAR(free_run(g, from, {-1, 0, 0}, 10.0), 0.1, 1e-9);  // unknown right behind
  // the start cell's own state does not count
  g.set({0, 0, 0}, CellState::Occupied);
  EXPECT_NEAR(free_run(g, from, ex, 10.0), 2.2, 1e-9);
  // along a diagonal the first cell off the free row ends it
  const double d = free_run(g, from, (1 / std::sqrt(2.0)) * Vec3{1, 1, 0}, 10.0);
  EXPECT_LT(d, 0.2);
}

// tube_run: rays beside the centre line end where they leave known free space; a ray that
// starts outside it (a wall beside the vehicle) counts only once it has been in free space.
TEST(StopRay, TubeRunEndsWhereTheSweptTubeLeavesKnownFreeSpace) {
  const Vec3 from{0.1, 0.1, 0.1};  // the centre of cell (0, 0, 0)
  const Vec3 ex{1, 0, 0};
  HashGrid g(0.2);
  // a gallery free for |y|, |z| <= 0.7 m (cells -3..3), x from 0 to 8 m
  for (int x = 0; x < 40; ++x)
    for (int y = -3; y <= 3; ++y)
      for (int z = -3; z <= 3; ++z) g.set({x, y, z}, CellState::Free);
  EXPECT_EQ(tube_run(g, from, ex, 0.45, 8, 6.0), 6.0);
  // a cell never seen 0.45 m beside the line at x = 4.0-4.2 m: the centre line passes it, the
  // tube does not (its +y ray is at y = 0.55, in cell 2, and meets it at x = 4.0)
  g.set({20, 2, 0}, CellState::Unknown);
  EXPECT_EQ(free_run(g, from, ex, 6.0), 6.0);
  const double s = tube_run(g, from, ex, 0.45, 8, 6.0);
  EXPECT_LE(s, 4.0 - 0.1);
  EXPECT_GE(s, 4.0 - 0.1 - 0.1);
  EXPECT_EQ(tube_run(g, from, ex, 0.45, 0, 6.0), 6.0);  // no rays: no tube
  EXPECT_EQ(tube_run(g, from, ex, 0.2, 8, 6.0), 6.0);   // a thinner tube passes beside it
  // backwards the gallery ends at x = 0: the tube's rays leave it a cell on
  EXPECT_NEAR(tube_run(g, from, -1.0 * ex, 0.45, 8, 6.0), 0.1, 1e-9);
  // flying 0.3 m from a wall (occupied at y = 0.6-0.8 m): the outer rays start in it and are
  // not blocked by it; the inner ones (0.225 m) run in the free row beside it
  HashGrid w(0.2);
  for (int x = 0; x < 40; ++x)
    for (int z = -3; z <= 3; ++z) {
      for (int y = -3; y <= 2; ++y) w.set({x, y, z}, CellState::Free);
      w.set({x, 3, z}, CellState::Occupied);
    }
  const Vec3 near_wall{0.1, 0.3, 0.1};
  EXPECT_EQ(tube_run(w, near_wall, ex, 0.45, 8, 6.0), 6.0);
  // ... and the wall closing in to y = 0.4 m from x = 5 m blocks the inner ring there
  for (int x = 25; x < 40; ++x)
    for (int z = -3; z <= 3; ++z) w.set({x, 2, z}, CellState::Occupied);
  const double c = tube_run(w, near_wall, ex, 0.45, 8, 6.0);
  EXPECT_LE(c, 4.9);
  EXPECT_GE(c, 4.7);
}

// A cloud of points with a brute-force nearest(), as the host's obstacle index answers it.
struct PointCloud {
  std::vector<double> xyz;
  cavern_obstacles view() {
    cavern_obstacles o{};
    o.ctx = this;
    o.count = xyz.size() / 3;
    o.points = xyz.data();
    o.nearest = [](void* ctx, const double* p, size_t* index) {
      const auto& c = static_cast<PointCloud*>(ctx)->xyz;
      double best = std::numeric_limits<double>::infinity();
      for (size_t i = 0; i + 2 < c.size(); i += 3) {
        const double d = std::hypot(c[i] - p[0], c[i + 1] - p[1], c[i + 2] - p[2]);
        if (d < best) {
          best = d;
          if (index) *index = i / 3;
        }
      }
      return best;
    };
    return o;
  }
};

// cloud_run: the ray stops where it comes within the radius of a point, wherever that point
// is beside the ray, and a vehicle already inside the radius may go on as long as it comes
// no closer.
TEST(StopRay, CloudRunStopsWhereTheRayComesWithinTheRadius) {
  const Vec3 ex{1, 0, 0};
  PointCloud pc;
  cavern_obstacles empty = pc.view();
  EXPECT_EQ(cloud_run(empty, {0, 0, 0}, ex, 0.45, 8.0), 8.0);
  pc.xyz = {5, 0.3, 0};  // 0.3 m beside the line at x = 5: within 0.45 from x = 5 - 0.335
  cavern_obstacles c = pc.view();
  const double s = cloud_run(c, {0, 0, 0}, ex, 0.45, 8.0);
  EXPECT_LE(s, 5 - std::sqrt(0.45 * 0.45 - 0.09));        // never past the first such point
  EXPECT_GE(s, 5 - std::sqrt(0.45 * 0.45 - 0.09) - 0.1);  // and within a step of it
  EXPECT_EQ(cloud_run(c, {0, 0, 0}, {-1, 0, 0}, 0.45, 8.0), 8.0);  // away from it: free
  EXPECT_EQ(cloud_run(c, {0, 0, 0}, ex, 0.25, 8.0), 8.0);          // a radius under 0.3 m passes
  EXPECT_EQ(cloud_run(c, {0, 0, 0}, ex, 0.45, 4.0), 4.0);          // beyond the range
  // a wall 0.35 m to the side along the whole ray: flying along it is free, towards it is not
  pc.xyz.clear();
  for (int i = -20; i <= 100; ++i) pc.xyz.insert(pc.xyz.end(), {0.1 * i, 0.35, 0});
  c = pc.view();
  EXPECT_EQ(cloud_run(c, {0, 0, 0}, ex, 0.45, 8.0), 8.0);
  const Vec3 slant{std::cos(0.2), std::sin(0.2), 0};  // 11 deg towards the wall
  EXPECT_LT(cloud_run(c, {0, 0, 0}, slant, 0.45, 8.0), 0.5);
}

// stop_speed_cap: v lag + v^2 / (2 a) = d exactly, 0 at and below d = 0, increasing in d and
// decreasing in the lag.
TEST(StopRay, SpeedCapStopsWithinTheDistance) {
  EXPECT_EQ(stop_speed_cap(0, 3, 0.3), 0);
  EXPECT_EQ(stop_speed_cap(-1, 3, 0.3), 0);
  EXPECT_NEAR(stop_speed_cap(6, 3, 0), 6.0, 1e-12);  // v^2 / 6 = 6
  double last = 0;
  for (double d = 0.1; d < 20; d += 0.1) {
    const double v = stop_speed_cap(d, 3, 0.3);
    EXPECT_NEAR(v * 0.3 + v * v / 6, d, 1e-9);
    EXPECT_GT(v, last);
    EXPECT_LT(v, stop_speed_cap(d, 3, 0.1));
    last = v;
  }
}

TEST(AStar, ShortestPathInAMaze) {
  Maze mz(10, 10, kMaze);
  const AStarParams p = maze_params();
  AStar a(mz.g, p);
  const GridKey s{9, 1, 0}, goal{4, 5, 0};  // from outside to the centre pocket
  const auto r = a.plan(mz.g.center(s), mz.g.center(goal));
  ASSERT_TRUE(r.found);
  const double ref = mz.shortest(s, goal);
  ASSERT_GT(ref, 0);
  EXPECT_NEAR(r.length_m, ref, 1e-4);
  EXPECT_EQ(r.cells.front(), s);
  EXPECT_EQ(r.cells.back(), goal);
  for (size_t i = 1; i < r.cells.size(); ++i) {
    EXPECT_EQ(mz.g.state(r.cells[i]), CellState::Free);
    const GridKey d{r.cells[i].x - r.cells[i - 1].x, r.cells[i].y - r.cells[i - 1].y,
                    r.cells[i].z - r.cells[i - 1].z};
    EXPECT_LE(std::abs(d.x) + std::abs(d.y) + std::abs(d.z), 3);
  }
}

TEST(AStar, NoPathWhenBlocked) {
  auto rows = kMaze;
  rows[2][7] = '#';  // close the inner ring's only opening towards the centre
  rows[6][2] = '#';
  Maze mz(10, 10, rows);
  const AStarParams p = maze_params();
  AStar a(mz.g, p);
  const auto r = a.plan(mz.g.center({9, 1, 0}), mz.g.center({4, 5, 0}));
  EXPECT_FALSE(r.found);
  EXPECT_LT(mz.shortest({9, 1, 0}, {4, 5, 0}), 0);
  // Unknown cells are not traversable away from the start and the goal either.
  HashGrid g(0.2);
  for (int x = 0; x < 30; ++x)
    if (x < 10 || x >= 15) g.set({x, 0, 0}, CellState::Free);
  AStar b(g, p);
  EXPECT_FALSE(b.plan(g.center({0, 0, 0}), g.center({29, 0, 0})).found);
}

// A known-free room 6 x 4 x 2 m of 0.2 m cells (occupied walls) with a pillar at x 2.6-3.4 m
// from the wall at y = 0 to y = 0.2 * pillar_end m; occ (if given) gets the occupied cells.
HashGrid pillar_room(int pillar_end, std::vector<GridKey>* occ = nullptr) {
  HashGrid g(0.2);
  for (int x = -1; x <= 30; ++x)
    for (int y = -1; y <= 20; ++y)
      for (int z = -1; z <= 10; ++z) {
        const bool wall = x < 0 || x >= 30 || y < 0 || y >= 20 || z < 0 || z >= 10;
        const bool o = wall || (x >= 13 && x < 17 && y < pillar_end);
        g.set({x, y, z}, o ? CellState::Occupied : CellState::Free);
        if (o && occ) occ->push_back({x, y, z});
      }
  return g;
}

// clearance 0.45 m everywhere, no relaxed start or goal, the goal cell itself
AStarParams exact_params() {
  AStarParams p;
  p.clearance_m = 0.45;
  p.start_relax_m = 0;
  p.goal_relax_m = 0;
  p.goal_tolerance_m = 0;
  return p;
}

TEST(AStar, PathKeepsClearance) {
  // the pillar in the middle
  std::vector<GridKey> occ;
  HashGrid g = pillar_room(14, &occ);
  const AStarParams p = exact_params();
  AStar a(g, p);
  const Vec3 s = g.center({3, 3, 5}), goal = g.center({27, 3, 5});
  const auto r = a.plan(s, goal);
  ASSERT_TRUE(r.found);
  double min_d = 1e9;
  for (const auto& c : r.cells)
    for (const auto& o : occ) min_d = std::min(min_d, cell_distance(g, g.center(c), o));
  EXPECT_GE(min_d, 0.45);
  // it has to go round the pillar: through y >= 14 + clearance
  double max_y = 0;
  for (const auto& c : r.path) max_y = std::max(max_y, c[1]);
  EXPECT_GT(max_y, 14 * 0.2 + 0.45);
  // a gap narrower than 2 * clearance is not passable
  for (int z = 0; z < 10; ++z)
    for (int y = 14; y < 20; ++y)
      if (y < 18) g.set({15, y, z}, CellState::Occupied);  // leaves 0.4 m: too narrow
  AStar a2(g, p);
  EXPECT_FALSE(a2.plan(s, goal).found);
}

// shortcut_path pulls A*'s zig-zags straight round the pillar: every point of the pulled
// polyline keeps the clearance (less a cell's half-diagonal: segment_clear checks the cells
// a segment passes), it is no longer than the grid path, and its spline is flown faster at
// the bend limit than the grid path's spline is. A run too short for any shortcut
// gives back the grid path itself.
TEST(AStar, ShortcutPathIsStraightAndKeepsClearance) {
  std::vector<GridKey> occ;
  const HashGrid g = pillar_room(14, &occ);
  const AStarParams p = exact_params();
  AStar a(g, p);
  const auto r = a.plan(g.center({2, 2, 3}), g.center({27, 4, 7}));
  ASSERT_TRUE(r.found);
  const std::vector<Vec3> pulled = shortcut_path(a, r.path, 20.0, g.resolution());
  auto length = [](const std::vector<Vec3>& v) {
    double l = 0;
    for (size_t i = 1; i < v.size(); ++i) l += dist(v[i - 1], v[i]);
    return l;
  };
  auto min_distance = [&](const std::vector<Vec3>& v) {
    double d = 1e9;
    for (size_t i = 1; i < v.size(); ++i)
      for (int k = 0; k <= 20; ++k) {
        const Vec3 q = v[i - 1] + (k / 20.0) * (v[i] - v[i - 1]);
        for (const auto& o : occ) d = std::min(d, cell_distance(g, q, o));
      }
    return d;
  };
  // the time to fly the path's spline at the bend limit (4 m/s^2 lateral, 3 m/s^2 braking,
  // 5 m/s at most), as the explorer's speed profile does
  auto flight_s = [](const std::vector<Vec3>& v) {
    CarrotTracker c;
    c.reset(catmull_rom(thin_path(v, 1.0, 0.15), 0.1));
    const std::vector<SplineSample> sm = c.samples();
    double t = 0;
    for (size_t i = 1; i < sm.size(); ++i) {
      c.update(sm[i].p, 2.0);
      t += (sm[i].s - sm[i - 1].s) / std::min(5.0, c.bend_speed_limit(4.0, 3.0, 6.0));
    }
    return t;
  };
  ASSERT_EQ(pulled.front(), r.path.front());
  ASSERT_EQ(pulled.back(), r.path.back());
  EXPECT_GE(min_distance(pulled), p.clearance_m - std::sqrt(3.0) * 0.1);
  EXPECT_LE(length(pulled), length(r.path) + 1e-9);
  const double t_grid = flight_s(r.path), t_pulled = flight_s(pulled);
  std::printf("grid path %.2f m, %.2f s at the bend limit; pulled %.2f m, %.2f s\n", length(r.path),
              t_grid, length(pulled), t_pulled);
  EXPECT_LT(t_pulled, 0.85 * t_grid);
  // no run: one step of the path at a time, every grid point kept
  const std::vector<Vec3> same = shortcut_path(a, r.path, 0.01, g.resolution());
  size_t j = 0;
  for (const Vec3& q : same)
    if (j < r.path.size() && dist(q, r.path[j]) < 1e-12) ++j;
  EXPECT_EQ(j, r.path.size());
  EXPECT_NEAR(length(same), length(r.path), 1e-9);
}

// With relaxed_start_tight the relaxed clearance near the start lets a vehicle close to a
// wall leave, but costs as a tight cell does: a start 0.5 m from the pillar's side, within
// start_relax_m of its end, goes round the end at the full clearance, where at full cost
// it cuts it at the relaxed one; a start 0.3 m from the side still finds its way out.
TEST(AStar, RelaxedCellsNearTheStartOnlyWhereNeeded) {
  std::vector<GridKey> occ;
  const HashGrid g = pillar_room(14, &occ);  // the pillar: x 2.6-3.4, y 0-2.8 m
  AStarParams p;  // clearance 0.45, relaxed to 0.3 within 1 m of the start
  p.goal_tolerance_m = 0;
  auto min_clearance = [&](const AStarResult& r) {
    double d = 1e9;
    for (size_t i = 1; i < r.cells.size(); ++i)
      for (const auto& o : occ) d = std::min(d, cell_distance(g, g.center(r.cells[i]), o));
    return d;
  };
  const Vec3 goal = g.center({22, 12, 5});
  {
    AStar full_cost(g, p);
    const auto r = full_cost.plan(g.center({10, 12, 5}), goal);
    ASSERT_TRUE(r.found);
    EXPECT_LT(min_clearance(r), p.clearance_m - 0.1) << "nothing to cut near the start";
  }
  p.relaxed_start_tight = true;
  AStar a(g, p);
  const auto r = a.plan(g.center({10, 12, 5}), goal);  // (2.1, 2.5): 0.5 m from the side
  ASSERT_TRUE(r.found);
  EXPECT_GE(min_clearance(r), p.clearance_m);
  const auto close = a.plan(g.center({11, 12, 5}), goal);  // 0.3 m from the side
  ASSERT_TRUE(close.found);
  EXPECT_GE(min_clearance(close), p.start_clearance_m - 1e-9);
}

TEST(Spline, PassesThroughWaypointsAndIsContinuous) {
  std::vector<Vec3> pts{{0, 0, 0}, {1, 0, 0}, {2, 1, 0}, {2, 2, 1}, {0, 3, 1}};
  auto s = catmull_rom(pts, 0.05);
  ASSERT_GT(s.size(), 20u);
  for (const auto& p : pts) {
    double best = 1e9;
    for (const auto& q : s) best = std::min(best, dist(p, q.p));
    EXPECT_LT(best, 1e-9);
  }
  for (size_t i = 1; i < s.size(); ++i) {
    EXPECT_LT(dist(s[i].p, s[i - 1].p), 0.1);
    EXPECT_GT(s[i].s, s[i - 1].s);
  }
  auto thin = thin_path({{0, 0, 0},
                         {0.2, 0, 0},
                         {0.4, 0, 0},
                         {0.6, 0, 0},
                         {0.8, 0, 0},
                         {1.0, 0, 0},
                         {1.2, 0, 0},
                         {2.05, 0, 0}},
                        0.5);
  EXPECT_EQ(thin.front()[0], 0.0);
  EXPECT_EQ(thin.back()[0], 2.05);
  EXPECT_LE(thin.size(), 5u);
}

// The farthest point of `path` from the polyline through `w`.
double worst_of(const std::vector<Vec3>& path, const std::vector<Vec3>& w) {
  double d = 0;
  for (const Vec3& c : path) {
    double best = 1e9;
    for (size_t k = 1; k < w.size(); ++k) {
      const Vec3 ab = w[k] - w[k - 1];
      const double u = std::clamp(dot(c - w[k - 1], ab) / dot(ab, ab), 0.0, 1.0);
      best = std::min(best, dist(c, w[k - 1] + u * ab));
    }
    d = std::max(d, best);
  }
  return d;
}

// An A* path of 0.2 m cells round the inner corner of an L (the corner at (1, 1)): with the
// spacing alone (1.5 m) a segment cuts the corner; with max_deviation every segment stays that
// close to the cells it skips, so the waypoints keep the path's clearance less that much.
TEST(Spline, ThinningKeepsTheCornersOfThePath) {
  std::vector<Vec3> path;
  for (int i = 0; i <= 10; ++i) path.push_back({0.2 * i, 0.5, 0});        // along y = 0.5 to x = 2
  for (int i = 1; i <= 10; ++i) path.push_back({2.0, 0.5 + 0.2 * i, 0});  // then up x = 2
  auto worst = [&](const std::vector<Vec3>& w) { return worst_of(path, w); };
  const auto spaced = thin_path(path, 1.5), kept = thin_path(path, 1.5, 0.1);
  EXPECT_GT(worst(spaced), 0.3) << "the test path has no corner to cut";
  EXPECT_LE(worst(kept), 0.1 + 1e-12);
  EXPECT_EQ(kept.front(), path.front());
  EXPECT_EQ(kept.back(), path.back());
  EXPECT_NE(std::find(kept.begin(), kept.end(), Vec3{2.0, 0.5, 0}), kept.end()) << "the corner";
  EXPECT_LE(kept.size(), 6u) << "straight runs are still thinned";
  // a bend just before the end (less than spacing / 2) is kept, not dropped with the rule that
  // keeps the last segment from being tiny
  const std::vector<Vec3> hook{{0, 0, 0},   {0.2, 0, 0}, {0.4, 0, 0}, {0.6, 0, 0},   {0.8, 0, 0},
                               {1.0, 0, 0}, {1.2, 0, 0}, {1.4, 0, 0}, {1.4, 0.2, 0}, {1.4, 0.4, 0}};
  const auto hooked = thin_path(hook, 1.0, 0.1);
  EXPECT_LE(worst_of(hook, hooked), 0.1 + 1e-12);
  EXPECT_NE(std::find(hooked.begin(), hooked.end(), Vec3{1.4, 0, 0}), hooked.end());
  // a staircase of 0.2 m cells at slope 1/3 (an A* path along an oblique wall) is thinned as a
  // straight line is: its cells stray at most 0.13 m from the chord
  std::vector<Vec3> stairs;
  for (int i = 0; i <= 30; ++i) stairs.push_back({0.2 * i, 0.2 * std::floor(i / 3.0 + 0.5), 0});
  EXPECT_LE(thin_path(stairs, 1.0, 0.15).size(), thin_path(stairs, 1.0).size() + 1);
}

TEST(Carrot, NeverMovesBackwards) {
  // A hairpin: out along y = 0, back along y = 0.6, so points of the return leg are close to
  // the outbound leg in space but far along the spline.
  std::vector<Vec3> pts;
  for (int i = 0; i <= 10; ++i) pts.push_back({double(i), 0, 0});
  pts.push_back({10.3, 0.3, 0});
  for (int i = 10; i >= 0; --i) pts.push_back({double(i), 0.6, 0});
  CarrotTracker c;
  c.reset(catmull_rom(pts, 0.1));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  size_t last = 0;
  double last_carrot_s = 0;
  const auto& sm = c.samples();
  for (size_t k = 0; k < sm.size(); k += 3) {
    Vec3 pos = sm[k].p + Vec3{u(rng), u(rng), u(rng)};
    if (k % 30 == 0 && k > 30) pos = sm[k - 30].p;  // the vehicle is pushed back
    const Vec3 carrot = c.update(pos, 2.0);
    EXPECT_GE(c.closest_index(), last);
    last = c.closest_index();
    // the carrot lies on the spline, 2 m ahead of the closest point (or at the end)
    double cs = -1;
    for (const auto& q : sm)
      if (dist(q.p, carrot) < 0.11) {
        cs = q.s;
        if (q.s >= c.closest_s()) break;
      }
    EXPECT_GE(cs, last_carrot_s - 0.11);
    last_carrot_s = std::max(last_carrot_s, cs);
    EXPECT_LE(dist(carrot, sm[c.closest_index()].p), 2.0 + 1e-9);
  }
  // On the outbound leg next to the return leg, the tracker stays on the outbound leg.
  CarrotTracker c2;
  c2.reset(catmull_rom(pts, 0.1));
  c2.update({1, 0.35, 0}, 2.0);
  EXPECT_LT(c2.closest_s(), 3.0);
  EXPECT_GT(c2.remaining_m(), 15.0);
}

TEST(Carrot, ChordLimitPullsBackOnBendsNotWhenOffTheLine) {
  // Straight 10 m along x, then a right-angle bend to +y.
  std::vector<Vec3> pts;
  for (int i = 0; i <= 10; ++i) pts.push_back({double(i), 0, 0});
  for (int i = 1; i <= 5; ++i) pts.push_back({10, double(i), 0});
  auto spl = catmull_rom(pts, 0.1);
  auto along = [&](const CarrotTracker& c, const Vec3& p) {
    double best = 1e9, s = 0;
    for (const auto& q : c.samples())
      if (dist(q.p, p) < best) best = dist(q.p, p), s = q.s;
    return s - c.closest_s();
  };
  // the closest sample moves at most 6 m per update: walk the tracker up to x first
  auto at = [&](CarrotTracker& c, const Vec3& p, double chord) {
    c.reset(spl);
    for (double x = 0; x < p[0]; x += 2) c.update({x, 0, 0}, 2.0, 6.0, chord);
    return c.update(p, 2.0, 6.0, chord);
  };
  // Half a metre off a straight stretch (three times the chord limit): the carrot stays the
  // full 2 m ahead, so the speed law does not crawl while the vehicle is off the line.
  for (double off : {0.0, 0.3, 0.5}) {
    CarrotTracker c;
    const Vec3 carrot = at(c, {3, off, 0}, 0.15);
    EXPECT_NEAR(along(c, carrot), 2.0, 0.11) << "offset " << off;
    EXPECT_NEAR(carrot[1], 0.0, 1e-6);
  }
  // 1 m before the bend the 2 m carrot would cut the corner: pulled back to about the corner,
  // whether the vehicle is on the line, outside the bend or inside it.
  for (double off : {0.0, -0.4, 0.4}) {
    CarrotTracker c;
    const Vec3 carrot = at(c, {9, off, 0}, 0.15);
    const double a = along(c, carrot);
    EXPECT_LT(a, 1.6) << "offset " << off;
    EXPECT_GT(a, 0.5) << "offset " << off;
    EXPECT_LT(carrot[1], 0.6);
  }
  // Without the limit (the paper's plain carrot) it is 2 m ahead on the bend too.
  CarrotTracker c;
  EXPECT_NEAR(along(c, at(c, {9, 0, 0}, 0.0)), 2.0, 0.11);
}

TEST(Carrot, BendSpeedLimitFollowsCurvatureAndDistance) {
  // Samples every 0.1 m: 20 m straight along x, then a quarter circle of radius R to +y,
  // then straight along +y.
  const double R = 2.0, ds = 0.1;
  std::vector<SplineSample> sm;
  auto add = [&](const Vec3& p) {
    const double s = sm.empty() ? 0 : sm.back().s + dist(sm.back().p, p);
    sm.push_back({p, s});
  };
  for (int i = 0; i <= 200; ++i) add({i * ds, 0, 0});
  const int na = static_cast<int>(std::lround(0.5 * M_PI * R / ds));
  for (int i = 1; i <= na; ++i) {
    const double a = 0.5 * M_PI * i / na;
    add({20 + R * std::sin(a), R * (1 - std::cos(a)), 0});
  }
  for (int i = 1; i <= 100; ++i) add({20 + R, R + i * ds, 0});
  CarrotTracker c;
  c.reset(sm);
  const double alat = 3, adec = 2;
  // far from the bend, nothing within the horizon bends
  EXPECT_TRUE(std::isinf(c.bend_speed_limit(alat, adec, 5.0)));
  // 10 m before the bend: sqrt(alat R + 2 adec d) with d within a chord of 10 m
  for (int k = 0; k < 3; ++k) c.update({10, 0, 0}, 2.0);  // the closest moves <= 6 m a call
  ASSERT_NEAR(c.closest_s(), 10.0, 1e-9);
  const double v10 = c.bend_speed_limit(alat, adec, 15.0);
  EXPECT_NEAR(v10, std::sqrt(alat * R + 2 * adec * 10.0), 0.25);
  // in the bend: the circle's own limit sqrt(alat R) (Menger curvature of an arc is exact)
  for (int k = 0; k < 5; ++k) c.update(sm[200 + na / 2].p, 2.0);
  ASSERT_GT(c.closest_index(), 200u);
  EXPECT_NEAR(c.bend_speed_limit(alat, adec, 1.0), std::sqrt(alat * R), 0.02);
  // a tighter allowance or a harder bend only lowers the limit
  EXPECT_LT(c.bend_speed_limit(1.0, adec, 1.0), c.bend_speed_limit(alat, adec, 1.0));
}

TEST(Replan, TriggersFireInTheThreeCases) {
  ExplorerParams p;  // 10 s period, 1 m near end
  EXPECT_EQ(replan_reason(false, 0, 0, 0, false, p), ReplanReason::Initial);
  EXPECT_EQ(replan_reason(true, 5, 0, 8, false, p), ReplanReason::None);
  EXPECT_EQ(replan_reason(true, 5, 0, 0.5, false, p), ReplanReason::NearEnd);
  EXPECT_EQ(replan_reason(true, 10.5, 0, 8, false, p), ReplanReason::Stale);
  EXPECT_EQ(replan_reason(true, 9.9, 0, 8, false, p), ReplanReason::None);
  EXPECT_EQ(replan_reason(true, 5, 0, 8, true, p), ReplanReason::Blocked);

  // Blocked: a new occupied cell near the remaining spline.
  HashGrid g(0.2);
  std::vector<SplineSample> s;
  for (int i = 0; i <= 50; ++i) s.push_back({{0.1 * i, 0.1, 0.1}, 0.1 * i});
  const double clr = 0.35;
  EXPECT_TRUE(path_blocked(g, s, 0, {g.key({3.0, 0.35, 0.1})}, clr));
  EXPECT_FALSE(path_blocked(g, s, 0, {g.key({3.0, 1.0, 0.1})}, clr));
  EXPECT_FALSE(path_blocked(g, s, 40, {g.key({1.0, 0.35, 0.1})}, clr));  // already passed
  EXPECT_FALSE(path_blocked(g, s, 0, {}, clr));
}

TEST(AStar, TightPassagesOnlyWhereNeeded) {
  // The room of PathKeepsClearance, its pillar reaching to the far wall but for a 0.4 m gap.
  std::vector<GridKey> occ;
  HashGrid g = pillar_room(18, &occ);
  auto min_clearance = [&](const GridKey& c) {
    double m = 1e9;
    for (const auto& o : occ) m = std::min(m, cell_distance(g, g.center(c), o));
    return m;
  };
  AStarParams p;
  p.clearance_m = 0.45;
  p.start_relax_m = 0;
  p.goal_relax_m = 0;
  const Vec3 s = g.center({3, 3, 5}), goal = g.center({27, 3, 5});
  {
    AStar a(g, p);
    EXPECT_FALSE(a.plan(s, goal).found);  // the gap is narrower than 2 x 0.45
  }
  p.tight_clearance_m = 0.05;
  p.tight_cost = 3;
  AStar a(g, p);
  const auto r = a.plan(s, goal);
  ASSERT_TRUE(r.found);
  int tight = 0;
  for (const auto& c : r.cells) {
    const double m = min_clearance(c);
    EXPECT_GE(m, 0.05);
    if (m < 0.45) {
      ++tight;
      // only in and next to the gap (x 13..16, y 18..19), never elsewhere in the open room
      EXPECT_GE(c.x, 10);
      EXPECT_LE(c.x, 19);
      EXPECT_GE(c.y, 15);
    }
  }
  EXPECT_GT(tight, 0);
  // The cost is the length plus (tight_cost - 1) x the length of the steps into tight cells,
  // so it is at least the length: the same path is found when the gap is wide enough at once.
  EXPECT_GT(r.length_m, 24 * 0.2);
}

// plan_best in the maze: the centre pocket is nearer in a straight line, the far corner by
// path; with equal prizes the corner wins, as the path costs say.
TEST(AStar, PlanBestRanksByPathCostNotStraightLine) {
  Maze mz(10, 10, kMaze);
  const AStarParams p = maze_params();
  AStar a(mz.g, p);
  const GridKey s{9, 1, 0}, pocket{4, 5, 0}, corner{0, 9, 0};
  const Vec3 sp = mz.g.center(s);
  ASSERT_LT(dist(sp, mz.g.center(pocket)), dist(sp, mz.g.center(corner)));
  const double to_pocket = mz.shortest(s, pocket), to_corner = mz.shortest(s, corner);
  ASSERT_GT(to_pocket, to_corner);
  const auto b = a.plan_best(sp, {mz.g.center(pocket), mz.g.center(corner)}, {5.0, 5.0}, 1.0);
  ASSERT_EQ(b.best, 1);
  ASSERT_TRUE(b.path.found);
  EXPECT_EQ(b.path.cells.back(), corner);
  EXPECT_NEAR(b.cost[1], to_corner, 1e-4);
  EXPECT_NEAR(b.path.length_m, to_corner, 1e-4);
  // the pocket could not have scored higher, so the search stopped before reaching it
  EXPECT_FALSE(b.cost[0] < std::numeric_limits<double>::infinity());
  EXPECT_FALSE(b.complete);
  // a prize large enough for the detour makes the pocket the better target
  const double extra = (to_pocket - to_corner) + 0.5;
  const auto b2 =
      a.plan_best(sp, {mz.g.center(pocket), mz.g.center(corner)}, {5.0 + extra, 5.0}, 1.0);
  ASSERT_EQ(b2.best, 0);
  EXPECT_NEAR(b2.cost[0], to_pocket, 1e-4);
  EXPECT_EQ(b2.path.cells.back(), pocket);
  // with the pocket walled off it is unreachable, and the search says so once it has
  // expanded everything
  auto rows = kMaze;
  rows[2][7] = '#';
  rows[6][2] = '#';
  Maze closed(10, 10, rows);
  AStar c(closed.g, p);
  const auto b3 = c.plan_best(sp, {closed.g.center(pocket)}, {5.0}, 1.0);
  EXPECT_EQ(b3.best, -1);
  EXPECT_FALSE(b3.path.found);
  EXPECT_TRUE(b3.complete);
  EXPECT_FALSE(b3.infeasible[0]);
}

// plan_best against brute force: one plan() per goal, the best of prize - weight * length.
// Random cluttered rooms, goals and prizes; no tight cells, so a path's cost is its length.
TEST(AStar, PlanBestEqualsBruteForceOverSinglePlans) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  int compared = 0, stopped_early = 0, none = 0;
  for (int room = 0; room < 6; ++room) {
    HashGrid g(0.2);
    for (int x = -1; x <= 40; ++x)
      for (int y = -1; y <= 25; ++y)
        for (int z = -1; z <= 8; ++z) {
          const bool gap = room % 3 != 2 && y >= 10 && y < 15 && z >= 2 && z < 7;
          const bool wall = x < 0 || x >= 40 || y < 0 || y >= 25 || z < 0 || z >= 8 ||
                            (x == 20 && !gap);
          g.set({x, y, z}, wall || u(rng) < 0.01 ? CellState::Occupied : CellState::Free);
        }
    AStarParams p;
    p.clearance_m = 0.3;
    p.start_relax_m = 0;
    p.goal_relax_m = 0;
    p.goal_tolerance_m = 0.4;
    for (int trial = 0; trial < 5; ++trial) {
      const Vec3 s = g.center({2 + int(15 * u(rng)), 2 + int(20 * u(rng)), 4});
      std::vector<Vec3> goals;
      std::vector<double> prize;
      const int n = 1 + int(8 * u(rng));
      for (int i = 0; i < n; ++i) {
        goals.push_back(g.center({1 + int(38 * u(rng)), 1 + int(23 * u(rng)), 1 + int(6 * u(rng))}));
        prize.push_back(8 * u(rng));
      }
      const double w = trial == 0 ? 0.0 : 0.05 + 2 * u(rng);
      AStar a(g, p);
      const auto b = a.plan_best(s, goals, prize, w);
      double brute = -std::numeric_limits<double>::infinity();
      for (int i = 0; i < n; ++i) {
        AStar one(g, p);
        const auto r = one.plan(s, goals[static_cast<size_t>(i)]);
        EXPECT_EQ(b.infeasible[static_cast<size_t>(i)], r.goal_infeasible);
        if (!r.found) {
          EXPECT_FALSE(b.cost[static_cast<size_t>(i)] < std::numeric_limits<double>::infinity());
          continue;
        }
        brute = std::max(brute, prize[static_cast<size_t>(i)] - w * r.length_m);
        if (b.cost[static_cast<size_t>(i)] < std::numeric_limits<double>::infinity())
          EXPECT_NEAR(b.cost[static_cast<size_t>(i)], r.length_m, 1e-4);
        else
          ++stopped_early;
      }
      if (b.best < 0) {
        EXPECT_EQ(brute, -std::numeric_limits<double>::infinity());
        ++none;
        continue;
      }
      const size_t k = static_cast<size_t>(b.best);
      EXPECT_NEAR(prize[k] - w * b.cost[k], brute, 1e-4);
      EXPECT_NEAR(b.path.length_m, b.cost[k], 1e-4);
      ++compared;
    }
  }
  // choices compared, searches that stopped before reaching every goal, and some with none
  EXPECT_GE(compared, 20);
  EXPECT_GT(stopped_early, 0);
  std::cout << compared << " choices, " << stopped_early << " goals not reached by the bound, "
            << none << " with no goal reachable\n";
}

// The memo of cell states changes nothing: random cluttered rooms, several targets per AStar
// object (as in one replan), the same paths, outcomes and expansions with and without it.
TEST(AStar, MemoOfCellStatesGivesTheSameSearches) {
  std::mt19937_64 rng(5);
  size_t found = 0, expansions = 0;
  std::uniform_real_distribution<double> u(0, 1);
  for (int room = 0; room < 4; ++room) {
    HashGrid g(0.2);
    for (int x = -1; x <= 40; ++x)
      for (int y = -1; y <= 25; ++y)
        for (int z = -1; z <= 8; ++z) {
          // A partition at x = 20: open through a gap in even rooms, closed in odd ones.
          const bool gap = room % 2 == 0 && y >= 10 && y < 15 && z >= 2 && z < 7;
          const bool wall = x < 0 || x >= 40 || y < 0 || y >= 25 || z < 0 || z >= 8 ||
                            (x == 20 && !gap);
          const double r = u(rng);
          if (wall || r < 0.004)
            g.set({x, y, z}, CellState::Occupied);
          else if (r < 0.97)
            g.set({x, y, z}, CellState::Free);  // the rest stays unknown
        }
    AStarParams p;
    p.clearance_m = 0.45;
    p.tight_clearance_m = 0.25;
    p.goal_tolerance_m = 0.4;
    p.max_expansions = 20000;
    std::vector<AStarResult> with[2];
    for (int memo = 0; memo < 2; ++memo) {
      p.memo_states = memo == 1;
      AStar a(g, p);
      std::mt19937_64 pick(room);
      for (int t = 0; t < 6; ++t) {
        const Vec3 s = g.center({2, 2, 4});
        const Vec3 goal = g.center({int(5 + 34 * u(pick)), int(2 + 21 * u(pick)), 4});
        with[memo].push_back(a.plan(s, goal));
      }
    }
    for (size_t t = 0; t < with[0].size(); ++t) {
      found += with[0][t].found ? 1 : 0;
      expansions += with[0][t].expansions;
      EXPECT_EQ(with[0][t].found, with[1][t].found);
      EXPECT_EQ(with[0][t].exhausted, with[1][t].exhausted);
      EXPECT_EQ(with[0][t].expansions, with[1][t].expansions);
      EXPECT_EQ(with[0][t].cells, with[1][t].cells);
    }
  }
  // Searches that succeed and searches that do not, of some size.
  EXPECT_GE(found, 8u);
  EXPECT_LE(found, 23u);
  EXPECT_GT(expansions, 10000u);
  std::cout << found << " of 24 found, " << expansions << " expansions\n";
}

// The open tour (tour.hpp). A spur behind the start: nearest-neighbour goes ahead first and
// comes back for it (7 m); the tour takes it first (5 m).
TEST(Tour, TakesTheSpurBehindFirst) {
  const std::vector<Vec3> pts{{0.9, 0, 0}, {2, 0, 0}, {-1, 0, 0}, {3, 0, 0}};
  const std::vector<size_t> order = open_tour({0, 0, 0}, pts);
  EXPECT_EQ(order, (std::vector<size_t>{2, 0, 1, 3}));
  EXPECT_NEAR(open_tour_length({0, 0, 0}, pts, order), 5.0, 1e-12);
  EXPECT_TRUE(open_tour({0, 0, 0}, {}).empty());
  EXPECT_EQ(open_tour({0, 0, 0}, {{1, 1, 1}}), (std::vector<size_t>{0}));
}

// Against brute force over every order of 7 random targets (5,040 each), 300 problems: the
// tour is a permutation, never shorter than the optimum (a check of the length), never longer
// than the nearest-neighbour tour, and no 2-opt reversal shortens it. Its gap to the optimum
// is printed and bounded: it is a local search, not an exact solver.
TEST(Tour, IsALocalOptimumNearTheBruteForceOne) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  int optimal = 0;
  double worst = 1.0, sum = 0;
  const int problems = 300;
  for (int t = 0; t < problems; ++t) {
    const Vec3 start{u(rng), u(rng), 0.1 * u(rng)};
    std::vector<Vec3> pts(7);
    for (auto& q : pts) q = {u(rng), u(rng), 0.1 * u(rng)};
    const std::vector<size_t> order = open_tour(start, pts);
    std::vector<size_t> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(sorted, (std::vector<size_t>{0, 1, 2, 3, 4, 5, 6}));
    const double len = open_tour_length(start, pts, order);
    std::vector<size_t> perm = sorted;
    double best = std::numeric_limits<double>::infinity();
    do best = std::min(best, open_tour_length(start, pts, perm));
    while (std::next_permutation(perm.begin(), perm.end()));
    // nearest neighbour
    std::vector<size_t> nn;
    std::vector<bool> used(7, false);
    Vec3 at = start;
    for (int k = 0; k < 7; ++k) {
      size_t b = 0;
      double bd = std::numeric_limits<double>::infinity();
      for (size_t j = 0; j < 7; ++j)
        if (!used[j] && dist(at, pts[j]) < bd) bd = dist(at, pts[j]), b = j;
      used[b] = true;
      nn.push_back(b);
      at = pts[b];
    }
    EXPECT_GE(len, best - 1e-9);
    EXPECT_LE(len, open_tour_length(start, pts, nn) + 1e-9);
    for (size_t i = 0; i < 7; ++i)
      for (size_t j = i + 1; j < 7; ++j) {
        std::vector<size_t> r = order;
        std::reverse(r.begin() + static_cast<std::ptrdiff_t>(i),
                     r.begin() + static_cast<std::ptrdiff_t>(j) + 1);
        EXPECT_GE(open_tour_length(start, pts, r), len - 1e-9) << "2-opt shortens it";
      }
    if (len <= best + 1e-9) ++optimal;
    worst = std::max(worst, len / best);
    sum += len / best;
  }
  std::cout << optimal << " of " << problems << " optimal, mean ratio " << sum / problems
            << ", worst " << worst << "\n";
  EXPECT_GE(optimal, problems * 8 / 10);
  EXPECT_LE(worst, 1.10);
}

// FlownGraph: a U flown along x at y = 0 (0 to 10 m), over to y = 5 m and back along x at
// y = 5 in 1 cm steps. The ends of the U are 5 m apart in a straight line and 25 m apart along
// the flight; closing the U (flying back to the start) links them.
TEST(Tour, FlownDistancesRunAlongTheFlight) {
  FlownGraph g;
  auto fly_to = [&](Vec3 from, const Vec3& to) {
    const double len = dist(from, to);
    for (int i = 0; i <= static_cast<int>(len * 100); ++i)
      g.add(from + (i / (len * 100)) * (to - from));
  };
  fly_to({0, 0, 1}, {10, 0, 1});
  fly_to({10, 0, 1}, {10, 5, 1});
  fly_to({10, 5, 1}, {0, 5, 1});
  EXPECT_NEAR(static_cast<double>(g.size()), 26.0, 1.0);  // a node a metre
  const std::vector<Vec3> pts{{0, 5.2, 1}, {10, 2.5, 1}};
  const auto d = flown_distances(g, {0, -0.2, 1}, pts);
  // 25.4 m round the U, less 2 - sqrt(2) at each corner, where the nodes a metre either side
  // are within the 1.5 m links
  EXPECT_NEAR(d[0][1], 25.4 - 2 * (2 - std::sqrt(2.0)), 0.1) << "round the U";
  EXPECT_NEAR(d[1][0], d[0][1], 1e-12);
  // the middle of the U's base is half a node spacing from its nearest node
  EXPECT_NEAR(d[0][2], 12.7 - (2 - std::sqrt(2.0)), 1.0);
  EXPECT_NEAR(d[1][2], 12.7 - (2 - std::sqrt(2.0)), 1.0);
  EXPECT_DOUBLE_EQ(d[0][0], 0.0);
  // with the straight line the far end of the U is as near as the middle of its base
  EXPECT_EQ(open_tour({0, -0.2, 1}, pts), (std::vector<size_t>{0, 1}));
  EXPECT_EQ(open_tour(d), (std::vector<size_t>{1, 0}));
  fly_to({0, 5, 1}, {0, 0.5, 1});  // back down: the nodes near the start link up
  const auto closed = flown_distances(g, {0, -0.2, 1}, pts);
  EXPECT_NEAR(closed[0][1], 5.4, 0.1);
  // an empty graph gives the straight line
  const auto straight = flown_distances(FlownGraph{}, {0, -0.2, 1}, pts);
  EXPECT_NEAR(straight[0][1], 5.4, 1e-12);
  // The route back from the U's start to its far end: with the closing links, down the short
  // side; with every link that is not between nodes consecutive in flight refused, round the U
  // by the flight's own order.
  const size_t start = g.nearest({0, 0, 1}), far = g.nearest({0, 5, 1});
  std::vector<size_t> pred;
  const auto dd = g.distances_from(start, &pred);
  const std::vector<size_t> shortcut = FlownGraph::route(pred, far);
  ASSERT_GE(shortcut.size(), 2u);
  EXPECT_EQ(shortcut.front(), start);
  EXPECT_EQ(shortcut.back(), far);
  EXPECT_NEAR(dd[far], 5.0, 0.6);
  double along = 0;
  for (size_t i = 1; i < shortcut.size(); ++i)
    along += dist(g.node(shortcut[i - 1]), g.node(shortcut[i]));
  EXPECT_NEAR(along, dd[far], 1e-9) << "the route's length is its distance";
  const auto refused = g.distances_from(start, &pred, [](size_t, size_t) { return false; });
  const std::vector<size_t> round = FlownGraph::route(pred, far);
  EXPECT_GT(refused[far], 20.0) << "round the U";
  for (size_t i = 1; i < round.size(); ++i)
    EXPECT_EQ(round[i] > round[i - 1] ? round[i] - round[i - 1] : round[i - 1] - round[i], 1u);
  EXPECT_TRUE(FlownGraph::route(pred, g.size()).empty());
}

}  // namespace
}  // namespace cavern::explore
