// Tests of the stop_hover backup: v_b, h_b and its interval lower bound.
// Compiled with -frounding-math (it holds RoundingGuards like the host does).
#include "backups/stop_hover/stop_hover.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <ostream>
#include <random>
#include <string>
#include <vector>

namespace cavern::plugins {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

cavern_kinematics kin(std::array<double, 3> v, std::array<double, 3> rpy, std::array<double, 3> w) {
  cavern_kinematics k{};
  for (int i = 0; i < 3; ++i) {
    k.position[i] = 10.0 * i;
    k.velocity[i] = v[i];
    k.rpy[i] = rpy[i];
    k.omega[i] = w[i];
  }
  return k;
}

struct HbCase {
  const char* name;
  cavern_kinematics k;
  double expected;
};
void PrintTo(const HbCase& c, std::ostream* os) { *os << c.name; }

class StopHoverSetTest : public ::testing::TestWithParam<HbCase> {};

// Defaults: 0.5 m/s, 60 deg/s, 15 deg; h_b = min of the normalised margins.
TEST_P(StopHoverSetTest, NormalisedMargins) {
  const StopHover b;
  EXPECT_NEAR(b.backup_set(GetParam().k), GetParam().expected, 1e-12) << GetParam().name;
}

INSTANTIATE_TEST_SUITE_P(
    StopHover, StopHoverSetTest,
    ::testing::Values(
        HbCase{"rest", kin({0, 0, 0}, {0, 0, 2.0}, {0, 0, 0}), 1.0},
        HbCase{"half_speed", kin({0.15, 0, -0.2}, {0, 0, 0}, {0, 0, 0}), 0.5},
        HbCase{"speed_threshold", kin({0, 0.5, 0}, {0, 0, 0}, {0, 0, 0}), 0.0},
        HbCase{"too_fast", kin({1.0, 0, 0}, {0, 0, 0}, {0, 0, 0}), -1.0},
        HbCase{"half_rate", kin({0, 0, 0}, {0, 0, 0}, {0, 30 * kDeg, 0}), 0.5},
        HbCase{"half_tilt_roll", kin({0, 0, 0}, {7.5 * kDeg, 0, 0}, {0, 0, 0}), 0.5},
        HbCase{"tilt_threshold_pitch", kin({0, 0, 0}, {0, -15 * kDeg, 0}, {0, 0, 0}), 0.0},
        HbCase{"worst_term_wins", kin({0.1, 0, 0}, {3 * kDeg, 0, 0}, {0, 0, 45 * kDeg}), 0.25}),
    [](const auto& pinfo) { return std::string(pinfo.param.name); });

TEST(StopHover, VelocityIsZero) {
  const StopHover b;
  double v[4] = {1, 1, 1, 1};
  b.velocity(kin({3, 2, 1}, {0.2, 0.1, 1}, {1, 1, 1}), v);
  for (double c : v) EXPECT_EQ(c, 0.0);
}

// A brute-force cavern_obstacles over a few points (nearest only, what the retreat uses).
struct FewPoints {
  std::vector<double> pts;
  cavern_obstacles abi{};
  explicit FewPoints(std::vector<double> p) : pts(std::move(p)) {
    abi.ctx = this;
    abi.count = pts.size() / 3;
    abi.points = pts.data();
    abi.nearest = [](void* ctx, const double* q, size_t* index) {
      const auto* self = static_cast<const FewPoints*>(ctx);
      double best = INFINITY;
      for (size_t i = 0; i < self->abi.count; ++i) {
        const double* o = &self->pts[3 * i];
        const double d = std::hypot(o[0] - q[0], o[1] - q[1], o[2] - q[2]);
        if (d < best) {
          best = d;
          if (index) *index = i;
        }
      }
      return best;
    };
  }
};

// Retreat: away from the nearest point, speed linear from retreat_speed_mps at d = 0 to 0 at
// D; zero at or beyond D, with retreat off, with no cloud, and through the cloud-less form.
TEST(StopHover, RetreatBacksAwayFromTheNearestPoint) {
  StopHover::Params p;
  p.retreat_distance_m = 1.0;
  p.retreat_speed_mps = 0.4;
  const StopHover b(p);
  // Position (0, 10, 20) (kin()); a point 0.5 m in +x, a farther one 0.8 m in -y.
  const FewPoints cloud({0.5, 10, 20, 0, 9.2, 20});
  cavern_kinematics k = kin({0.1, 0, 0}, {0, 0, 0}, {0, 0, 0});
  double v[4] = {9, 9, 9, 9};
  b.velocity(k, &cloud.abi, v);
  EXPECT_NEAR(v[0], -0.4 * 0.5, 1e-12);  // away from (0.5, 10, 20) at 0.4 (1 - 0.5 / 1)
  EXPECT_NEAR(v[1], 0.0, 1e-12);
  EXPECT_NEAR(v[2], 0.0, 1e-12);
  EXPECT_EQ(v[3], 0.0);
  // Now the -y point is the nearer one (0.3 m): +y at 0.4 (1 - 0.3).
  const FewPoints cloud2({0.5, 10, 20, 0, 9.7, 20});
  b.velocity(k, &cloud2.abi, v);
  EXPECT_NEAR(v[0], 0.0, 1e-12);
  EXPECT_NEAR(v[1], 0.4 * 0.7, 1e-12);
  // At and beyond D: zero.
  const FewPoints far({1.0, 10, 20});
  b.velocity(k, &far.abi, v);
  for (double c : v) EXPECT_EQ(c, 0.0);
  // No cloud, an empty cloud, the cloud-less form: zero.
  b.velocity(k, nullptr, v);
  for (double c : v) EXPECT_EQ(c, 0.0);
  const FewPoints none({});
  b.velocity(k, &none.abi, v);
  for (double c : v) EXPECT_EQ(c, 0.0);
  b.velocity(k, v);
  for (double c : v) EXPECT_EQ(c, 0.0);
  // Off (the default): zero next to a point.
  const StopHover off;
  off.velocity(k, &cloud2.abi, v);
  for (double c : v) EXPECT_EQ(c, 0.0);
}

TEST(StopHover, RetreatSpeedMustStayInsideTheBackupSet) {
  EXPECT_NO_THROW(StopHover::param_table().parse_text(R"({"retreat_distance_m": 1})"));
  try {
    StopHover::param_table().parse_text(R"({"retreat_speed_mps": 0.5})");
    ADD_FAILURE() << "retreat_speed_mps = max_speed_mps was accepted";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("retreat_speed_mps: expected a number below "
                                         "max_speed_mps (0.5), got 0.5"),
              std::string::npos)
        << e.what();
  }
}

// Over random boxes, the lower bound never exceeds h_b at any point of the box (10 points a
// box, corners included), whether or not the caller holds a RoundingGuard; on a degenerate box
// it is within 1e-9 of h_b.
class StopHoverLowerTest : public ::testing::TestWithParam<bool> {};

TEST_P(StopHoverLowerTest, SoundLowerBound) {
  const bool under_guard = GetParam();
  const StopHover b(StopHover::Params{0.8, 45.0, 20.0});
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto around = [&](double centre_span, double width_scale, cavern_interval& iv) {
    const double c = centre_span * (2 * uni(rng) - 1);
    const double h = uni(rng) < 0.2 ? 0.0 : width_scale * std::pow(10.0, -4.0 + 4.0 * uni(rng));
    iv = {c - h, c + h};
  };
  long violations = 0;
  for (int n = 0; n < 1000; ++n) {
    cavern_kinematics_interval box{};
    for (int i = 0; i < 3; ++i) {
      around(5, 1, box.position[i]);
      around(0.5, 0.3, box.velocity[i]);
      around(0.4, 0.2, box.rpy[i]);
      around(0.8, 0.5, box.omega[i]);
    }
    double lower;
    if (under_guard) {
      RoundingGuard guard;
      lower = b.backup_set_lower(box);
    } else {
      lower = b.backup_set_lower(box);
    }
    for (int p = 0; p < 10; ++p) {
      auto pick = [&](const cavern_interval& iv) {
        if (p < 2) return uni(rng) < 0.5 ? iv.lo : iv.hi;
        return std::clamp(iv.lo + (iv.hi - iv.lo) * uni(rng), iv.lo, iv.hi);
      };
      cavern_kinematics k{};
      for (int i = 0; i < 3; ++i) {
        k.position[i] = pick(box.position[i]);
        k.velocity[i] = pick(box.velocity[i]);
        k.rpy[i] = pick(box.rpy[i]);
        k.omega[i] = pick(box.omega[i]);
      }
      // h_b in double carries a few roundings of its own: allow 1e-12.
      if (lower > b.backup_set(k) + 1e-12) ++violations;
    }
  }
  EXPECT_EQ(violations, 0);

  // Tightness on a degenerate box.
  const cavern_kinematics k = kin({0.2, -0.1, 0.05}, {0.05, -0.1, 1.0}, {0.1, 0.2, -0.3});
  cavern_kinematics_interval pt{};
  for (int i = 0; i < 3; ++i) {
    pt.position[i] = {k.position[i], k.position[i]};
    pt.velocity[i] = {k.velocity[i], k.velocity[i]};
    pt.rpy[i] = {k.rpy[i], k.rpy[i]};
    pt.omega[i] = {k.omega[i], k.omega[i]};
  }
  double lower;
  if (under_guard) {
    RoundingGuard guard;
    lower = b.backup_set_lower(pt);
  } else {
    lower = b.backup_set_lower(pt);
  }
  EXPECT_LE(lower, b.backup_set(k) + 1e-12);
  EXPECT_GT(lower, b.backup_set(k) - 1e-9);
}

INSTANTIATE_TEST_SUITE_P(StopHover, StopHoverLowerTest, ::testing::Bool(), [](const auto& pinfo) {
  return std::string(pinfo.param ? "under_guard" : "no_guard");
});

}  // namespace
}  // namespace cavern::plugins
