// The faces of unknown space (core/unknown_space.hpp) against a brute force over a known box.
#include "core/unknown_space.hpp"

#include <cavern/plugin_abi.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

namespace cavern {
namespace {

// The map knows the cells inside [0, 2)^3 (10^3 cells of 0.2 m) and nothing else.
bool in_box(const double* p) {
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= 0 && p[a] < 2)) return false;
  return true;
}
const CellsFn kBox = [](const double* p, size_t n, uint8_t* out) {
  for (size_t i = 0; i < n; ++i) out[i] = in_box(p + 3 * i) ? 1 : 0;
};

using Face = std::array<long, 3>;  // the face centre in units of half a cell
std::set<Face> as_set(const std::vector<double>& pts, double cell) {
  std::set<Face> s;
  for (size_t i = 0; i + 2 < pts.size(); i += 3)
    s.insert({std::lround(pts[i] / (cell / 2)), std::lround(pts[i + 1] / (cell / 2)),
              std::lround(pts[i + 2] / (cell / 2))});
  return s;
}

// Every face between a cell inside the box and one outside, both centres within radius of
// centre, not within start_free of start.
std::set<Face> brute(const double* centre, double radius, const double* start, double free_m) {
  std::set<Face> s;
  const double c = 0.2;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 10; ++k) {
        const double in[3] = {(i + 0.5) * c, (j + 0.5) * c, (k + 0.5) * c};
        for (int a = 0; a < 3; ++a)
          for (int sgn : {-1, 1}) {
            double out[3] = {in[0], in[1], in[2]};
            out[a] += sgn * c;
            if (in_box(out)) continue;
            auto d = [&](const double* p, const double* q) {
              return std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
            };
            if (d(in, centre) > radius || d(out, centre) > radius) continue;
            const double f[3] = {(in[0] + out[0]) / 2, (in[1] + out[1]) / 2, (in[2] + out[2]) / 2};
            if (d(f, start) < free_m) continue;
            s.insert({std::lround(f[0] / (c / 2)), std::lround(f[1] / (c / 2)),
                      std::lround(f[2] / (c / 2))});
          }
      }
  return s;
}

TEST(UnknownFaces, AreTheFacesOfTheKnownRegionInsideTheBall) {
  const double far_start[3] = {50, 50, 50};
  struct Case {
    double centre[3], radius;
    const double* start;
    double free_m;
  };
  const double start[3] = {0.0, 1.0, 1.0};
  for (const Case& k : {Case{{1, 1, 1}, 3.0, far_start, 1.0},  // the whole box: 600 faces
                        Case{{1, 1, 1}, 1.0, far_start, 1.0},  // cut by the ball
                        Case{{0.3, 1.7, 0.9}, 1.5, far_start, 1.0},
                        Case{{1, 1, 1}, 3.0, start, 0.5}}) {  // less the start's ball
    SCOPED_TRACE(testing::Message() << "centre " << k.centre[0] << "," << k.centre[1] << ","
                                    << k.centre[2] << " radius " << k.radius);
    UnknownFaces p;
    p.within_m = k.radius;
    p.cell_m = 0.2;
    p.start_free_m = k.free_m;
    const std::vector<double> pts = unknown_faces(p, k.centre, k.start, kBox);
    const std::set<Face> got = as_set(pts, 0.2);
    EXPECT_EQ(got.size(), pts.size() / 3) << "each face once";
    EXPECT_EQ(got, brute(k.centre, k.radius, k.start, k.free_m));
    if (k.radius == 3.0 && k.start == far_start) {
      EXPECT_EQ(got.size(), 600u);
    }
    EXPECT_EQ(unknown_faces(p, k.centre, k.start, kBox), pts) << "deterministic";
  }
}

TEST(UnknownFaces, NoneWhenOffOrAllKnown) {
  const double c[3] = {1, 1, 1}, s[3] = {9, 9, 9};
  UnknownFaces p;
  p.within_m = 0;
  EXPECT_TRUE(unknown_faces(p, c, s, kBox).empty());
  p.within_m = 3;
  const CellsFn all = [](const double*, size_t n, uint8_t* out) { std::fill(out, out + n, 1); };
  EXPECT_TRUE(unknown_faces(p, c, s, all).empty());
  const double nan_centre[3] = {1, NAN, 1};
  EXPECT_TRUE(unknown_faces(p, nan_centre, s, kBox).empty());
}

// A 2 x 2 x 2 block of occupied cells, [0.8, 1.2)^3, inside the known box.
bool in_block(const double* p) {
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= 0.8 && p[a] < 1.2)) return false;
  return true;
}
const CellsFn kBoxWithBlock = [](const double* p, size_t n, uint8_t* out) {
  for (size_t i = 0; i < n; ++i)
    out[i] = in_block(p + 3 * i) ? CAVERN_CELL_OCCUPIED
             : in_box(p + 3 * i) ? CAVERN_CELL_FREE
                                 : CAVERN_CELL_UNKNOWN;
};

// With occupied off an occupied cell is just known; with it on, the block's 24 outer faces
// (towards free cells) come too, also within start_free_m of the start (a wall near the start
// is a wall), and only those within the ball.
TEST(UnknownFaces, OccupiedCellsGiveTheirFacesTowardsFreeCells) {
  const double centre[3] = {1, 1, 1}, far_start[3] = {50, 50, 50};
  UnknownFaces p;
  p.within_m = 3;
  p.cell_m = 0.2;
  const std::set<Face> box = brute(centre, 3, far_start, 1.0);
  EXPECT_EQ(as_set(unknown_faces(p, centre, far_start, kBoxWithBlock), 0.2), box);
  p.occupied = true;
  std::set<Face> block;  // in half cells: the block spans [8, 12) on each axis
  for (int a = 0; a < 3; ++a)
    for (long side : {8L, 12L})
      for (long u : {9L, 11L})
        for (long v : {9L, 11L}) {
          Face f{};
          f[a] = side;
          f[(a + 1) % 3] = u;
          f[(a + 2) % 3] = v;
          block.insert(f);
        }
  ASSERT_EQ(block.size(), 24u);
  std::set<Face> want = box;
  want.insert(block.begin(), block.end());
  const std::vector<double> pts = unknown_faces(p, centre, far_start, kBoxWithBlock);
  EXPECT_EQ(as_set(pts, 0.2), want);
  EXPECT_EQ(pts.size() / 3, want.size()) << "each face once";
  // the start at the block: its faces stay, the box's faces near it (none within 0.5 m) too
  const double start[3] = {1, 1, 1};
  p.start_free_m = 0.5;
  EXPECT_EQ(as_set(unknown_faces(p, centre, start, kBoxWithBlock), 0.2), want);
  // a small ball around a point beside the block: only the block's faces within it
  const double beside[3] = {1.5, 1.0, 1.0};
  p.within_m = 0.45;
  std::set<Face> near;
  for (const Face& f : block) {
    const double q[3] = {f[0] * 0.1, f[1] * 0.1, f[2] * 0.1};
    const double free_c[3] = {q[0] + (f[0] == 12  ? 0.1
                                      : f[0] == 8 ? -0.1
                                                  : 0),
                              q[1] + (f[1] == 12  ? 0.1
                                      : f[1] == 8 ? -0.1
                                                  : 0),
                              q[2] + (f[2] == 12  ? 0.1
                                      : f[2] == 8 ? -0.1
                                                  : 0)};
    const double occ_c[3] = {2 * q[0] - free_c[0], 2 * q[1] - free_c[1], 2 * q[2] - free_c[2]};
    auto d = [&](const double* a) {
      return std::hypot(a[0] - beside[0], a[1] - beside[1], a[2] - beside[2]);
    };
    if (d(free_c) <= 0.45 && d(occ_c) <= 0.45) near.insert(f);
  }
  EXPECT_FALSE(near.empty());
  EXPECT_EQ(as_set(unknown_faces(p, beside, far_start, kBoxWithBlock), 0.2), near);
}

}  // namespace
}  // namespace cavern
