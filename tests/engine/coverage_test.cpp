// CoverageTracker (core/coverage.hpp): coverage, when each voxel became known, and the
// top-down columns of coverage_map.csv, against a map whose known region grows by hand.
#include "core/coverage.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace cavern {
namespace {

// Two columns at (0.25, 0.25) and (0.75, 0.25) with 3 and 2 voxels, and one at (0.25, 0.75)
// with 1; listed out of column order on purpose.
std::vector<double> voxels() {
  return {0.75, 0.25, 0.25,   // column B
          0.25, 0.25, 0.25,   // column A
          0.25, 0.75, 0.25,   // column C
          0.25, 0.25, 0.75,   // A
          0.75, 0.25, 0.75,   // B
          0.25, 0.25, 1.25};  // A
}

// A map that knows every point with z below `below`, and counts the points it was asked about.
struct Map {
  double below = 0;
  size_t asked = 0;
  bool fail = false;
  CoverageTracker::Known fn() {
    return [this](const double* p, size_t n, uint8_t* out) {
      if (fail) return false;
      asked += n;
      for (size_t i = 0; i < n; ++i) out[i] = p[3 * i + 2] < below ? 1 : 0;
      return true;
    };
  }
};

TEST(Coverage, StampsEachVoxelOnceAndWritesTheColumns) {
  CoverageTracker c(voxels());
  Map m;
  EXPECT_EQ(c.total(), 6u);
  EXPECT_EQ(c.coverage(), 0.0);
  m.below = 0.5;  // the three voxels at z = 0.25
  ASSERT_TRUE(c.update(1.0, m.fn()));
  EXPECT_EQ(m.asked, 6u);
  EXPECT_DOUBLE_EQ(c.coverage(), 0.5);
  m.fail = true;  // a failed query changes nothing
  EXPECT_FALSE(c.update(2.0, m.fn()));
  EXPECT_DOUBLE_EQ(c.coverage(), 0.5);
  m.fail = false;
  m.below = 1.0;  // and the two at z = 0.75; only the three not known yet are asked about
  ASSERT_TRUE(c.update(3.0, m.fn()));
  EXPECT_EQ(m.asked, 9u);
  EXPECT_DOUBLE_EQ(c.coverage(), 5.0 / 6.0);
  std::ostringstream out;
  c.write_map(out);
  EXPECT_EQ(out.str(),
            "x,y,free,known,t_first,t_all\n"
            "0.25,0.25,3,2,1,nan\n"  // A: z = 1.25 is never known
            "0.25,0.75,1,1,1,1\n"    // C
            "0.75,0.25,2,2,1,3\n");  // B: all known, the last at 3 s
  m.below = 2.0;
  ASSERT_TRUE(c.update(4.0, m.fn()));
  EXPECT_EQ(c.coverage(), 1.0);
  ASSERT_TRUE(c.update(5.0, m.fn()));  // nothing left to ask about
  EXPECT_EQ(m.asked, 10u);
  std::ostringstream all;
  c.write_map(all);
  EXPECT_NE(all.str().find("0.25,0.25,3,3,1,4\n"), std::string::npos) << all.str();
}

TEST(Coverage, NeverKnownColumnsHaveNoTimes) {
  CoverageTracker c({1.0, 2.0, 3.0});
  Map m;
  ASSERT_TRUE(c.update(1.0, m.fn()));
  std::ostringstream out;
  c.write_map(out);
  EXPECT_EQ(out.str(), "x,y,free,known,t_first,t_all\n1,2,1,0,nan,nan\n");
  EXPECT_TRUE(std::isnan(CoverageTracker({}).coverage()));
}

}  // namespace
}  // namespace cavern
