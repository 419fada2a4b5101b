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

// With occupied off an occupied cell is just known. With it on, the centres of the block's 8
// cells come too (each borders a free cell), also within start_free_m of the start (a wall
// near the start is a wall), only those within the ball, and not those the sensed cloud
// covers.
TEST(UnknownFaces, OccupiedCellsThatBorderFreeSpaceAndAreNotCoveredGiveTheirCentres) {
  const double centre[3] = {1, 1, 1}, far_start[3] = {50, 50, 50};
  UnknownFaces p;
  p.within_m = 3;
  p.cell_m = 0.2;
  const std::set<Face> box = brute(centre, 3, far_start, 1.0);
  EXPECT_EQ(as_set(unknown_faces(p, centre, far_start, kBoxWithBlock), 0.2), box);
  p.occupied = true;
  std::set<Face> block;  // cell centres in half cells: 9 and 11 on each axis
  for (long i : {9L, 11L})
    for (long j : {9L, 11L})
      for (long k : {9L, 11L}) block.insert({i, j, k});
  std::set<Face> want = box;
  want.insert(block.begin(), block.end());
  const std::vector<double> pts = unknown_faces(p, centre, far_start, kBoxWithBlock);
  EXPECT_EQ(as_set(pts, 0.2), want);
  EXPECT_EQ(pts.size() / 3, want.size()) << "each point once";
  // the start at the block: its cells stay (the box's faces are all > 0.5 m from it)
  const double start[3] = {1, 1, 1};
  p.start_free_m = 0.5;
  EXPECT_EQ(as_set(unknown_faces(p, centre, start, kBoxWithBlock), 0.2), want);
  // a ball of 0.25 m around (1.3, 1.1, 1.1): the cell centred at (1.1, 1.1, 1.1) and its free
  // neighbour (1.3, 1.1, 1.1) only
  const double beside[3] = {1.3, 1.1, 1.1};
  p.within_m = 0.25;
  EXPECT_EQ(as_set(unknown_faces(p, beside, far_start, kBoxWithBlock), 0.2),
            (std::set<Face>{{11, 11, 11}}));
  // a cloud with one point in the cell centred at (0.9, 0.9, 0.9): that cell is left out
  p.within_m = 3;
  const CoveredFn covered = [](const double* lo, const double* hi) {
    const double q[3] = {0.85, 0.95, 0.81};
    for (int a = 0; a < 3; ++a)
      if (!(q[a] >= lo[a] && q[a] <= hi[a])) return false;
    return true;
  };
  std::set<Face> less = want;
  less.erase({9, 9, 9});
  EXPECT_EQ(as_set(unknown_faces(p, centre, far_start, kBoxWithBlock, covered), 0.2), less);
}

}  // namespace
}  // namespace cavern
