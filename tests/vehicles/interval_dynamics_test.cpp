// The interval evaluation of each vehicle's f must contain the double evaluation at every
// point of the box. Compiled with -frounding-math (INTERVAL_SOURCES).
#include <gtest/gtest.h>

#include <array>
#include <cavern/interval.hpp>
#include <cmath>
#include <functional>
#include <numbers>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "vehicles/point_mass/point_mass_model.hpp"
#include "vehicles/quadrotor16/quadrotor16_model.hpp"

namespace cavern::plugins {
namespace {

using DoubleF = std::function<void(const double*, const double*, const double*, double*)>;
using IntervalF =
    std::function<void(const IntervalRaw*, const double*, const IntervalRaw*, IntervalRaw*)>;

struct ModelCase {
  std::string name;
  DoubleF f;
  IntervalF fi;
  std::vector<std::pair<double, double>> centre_range;  // per state: where box centres lie
  std::pair<double, double> input_range;
};
void PrintTo(const ModelCase& c, std::ostream* os) { *os << c.name; }

ModelCase quadrotor_case() {
  static const Quadrotor16Model m;
  const double pi = std::numbers::pi;
  std::vector<std::pair<double, double>> r;
  for (int i = 0; i < 3; ++i) r.push_back({-50, 50});
  for (int i = 0; i < 3; ++i) r.push_back({-6, 6});
  r.push_back({-1.0, 1.0});  // roll
  r.push_back({-1.2, 1.2});  // pitch, away from the sec/tan singularity at 90 deg
  r.push_back({-pi, pi});    // yaw
  for (int i = 0; i < 3; ++i) r.push_back({-4, 4});
  for (int i = 0; i < 4; ++i) r.push_back({0, 900});
  return {"quadrotor16",
          [](const double* x, const double* u, const double* d, double* xd) {
            m.dynamics(x, u, d, xd);
          },
          [](const IntervalRaw* x, const double* u, const IntervalRaw* d, IntervalRaw* xd) {
            m.dynamics_interval(x, u, d, xd);
          },
          r,
          {0.0, 11.1}};
}

ModelCase point_mass_case() {
  static const PointMassModel m;
  std::vector<std::pair<double, double>> r;
  for (int i = 0; i < 3; ++i) r.push_back({-50, 50});
  for (int i = 0; i < 3; ++i) r.push_back({-8, 8});
  return {"point_mass",
          [](const double* x, const double* u, const double* d, double* xd) {
            m.dynamics(x, u, d, xd);
          },
          [](const IntervalRaw* x, const double* u, const IntervalRaw* d, IntervalRaw* xd) {
            m.dynamics_interval(x, u, d, xd);
          },
          r,
          {-8.0, 8.0}};
}

struct Box {
  std::vector<double> lo, hi;
  std::array<double, 3> d_lo, d_hi;
  std::array<double, 4> u;
};

class IntervalDynamicsTest : public ::testing::TestWithParam<ModelCase> {};

// 1,000 random boxes (half-widths log-uniform from 1e-7 to 1e-1 of each range, some
// components degenerate) x 10 points each (two random corners, eight uniform) = 10,000 points.
TEST_P(IntervalDynamicsTest, ContainsDoubleEvaluation) {
  const ModelCase& c = GetParam();
  const size_t n = c.centre_range.size();
  std::mt19937_64 rng(0xC0FFEE);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int kBoxes = 1000, kPointsPerBox = 10;

  std::vector<Box> boxes(kBoxes);
  for (auto& b : boxes) {
    b.lo.resize(n);
    b.hi.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const auto [a, z] = c.centre_range[i];
      const double centre = a + (z - a) * uni(rng);
      const double half = uni(rng) < 0.1 ? 0.0 : (z - a) * std::pow(10.0, -7.0 + 6.0 * uni(rng));
      b.lo[i] = centre - half;
      b.hi[i] = centre + half;
    }
    for (int i = 0; i < 3; ++i) {
      const double centre = -1.0 + 2.0 * uni(rng), half = std::pow(10.0, -3.0 + 3.0 * uni(rng));
      b.d_lo[i] = centre - half;
      b.d_hi[i] = centre + half;
    }
    for (auto& u : b.u)
      u = c.input_range.first + (c.input_range.second - c.input_range.first) * uni(rng);
  }

  // Interval evaluations only, under one guard.
  std::vector<std::vector<IntervalRaw>> out(kBoxes, std::vector<IntervalRaw>(n));
  {
    RoundingGuard guard;
    std::vector<IntervalRaw> xi(n);
    IntervalRaw di[3];
    for (int k = 0; k < kBoxes; ++k) {
      const Box& b = boxes[k];
      for (size_t i = 0; i < n; ++i) xi[i] = IntervalRaw(b.lo[i], b.hi[i]);
      for (int i = 0; i < 3; ++i) di[i] = IntervalRaw(b.d_lo[i], b.d_hi[i]);
      c.fi(xi.data(), b.u.data(), di, out[k].data());
    }
  }

  long misses = 0, checked = 0;
  std::vector<double> x(n), xd(n);
  double d[3];
  for (int k = 0; k < kBoxes; ++k) {
    const Box& b = boxes[k];
    for (size_t i = 0; i < n; ++i) {
      ASSERT_TRUE(std::isfinite(out[k][i].lower()) && std::isfinite(out[k][i].upper()))
          << "box " << k << " state " << i;
    }
    for (int p = 0; p < kPointsPerBox; ++p) {
      auto pick = [&](double lo, double hi) {
        if (p < 2) return uni(rng) < 0.5 ? lo : hi;
        return std::clamp(lo + (hi - lo) * uni(rng), lo, hi);
      };
      for (size_t i = 0; i < n; ++i) x[i] = pick(b.lo[i], b.hi[i]);
      for (int i = 0; i < 3; ++i) d[i] = pick(b.d_lo[i], b.d_hi[i]);
      c.f(x.data(), b.u.data(), d, xd.data());
      for (size_t i = 0; i < n; ++i) {
        ++checked;
        if (!(out[k][i].lower() <= xd[i] && xd[i] <= out[k][i].upper())) {
          if (++misses <= 5)
            ADD_FAILURE() << c.name << " box " << k << " state " << i << ": " << xd[i]
                          << " not in [" << out[k][i].lower() << ", " << out[k][i].upper() << "]";
        }
      }
    }
  }
  EXPECT_EQ(misses, 0) << "of " << checked << " component checks";
  EXPECT_EQ(checked, static_cast<long>(kBoxes) * kPointsPerBox * static_cast<long>(n));
}

// A degenerate box gives a tight enclosure: the interval is only a few roundings wide.
TEST_P(IntervalDynamicsTest, PointBoxIsTight) {
  const ModelCase& c = GetParam();
  const size_t n = c.centre_range.size();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    std::vector<double> x(n), xd(n);
    for (size_t i = 0; i < n; ++i)
      x[i] =
          c.centre_range[i].first + (c.centre_range[i].second - c.centre_range[i].first) * uni(rng);
    const double u[4] = {5, 6, 5.5, 4.5};
    const double d[3] = {0.5, -0.25, 0.125};
    c.f(x.data(), u, d, xd.data());
    std::vector<IntervalRaw> xi(n), out(n);
    IntervalRaw di[3];
    {
      RoundingGuard guard;
      for (size_t i = 0; i < n; ++i) xi[i] = IntervalRaw(x[i]);
      for (int i = 0; i < 3; ++i) di[i] = IntervalRaw(d[i]);
      c.fi(xi.data(), u, di, out.data());
    }
    for (size_t i = 0; i < n; ++i) {
      EXPECT_LE(out[i].lower(), xd[i]);
      EXPECT_GE(out[i].upper(), xd[i]);
      EXPECT_LT(out[i].upper() - out[i].lower(), 1e-9 * (1.0 + std::fabs(xd[i])))
          << c.name << " state " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Vehicles, IntervalDynamicsTest,
                         ::testing::Values(quadrotor_case(), point_mass_case()),
                         [](const auto& pinfo) { return pinfo.param.name; });

}  // namespace
}  // namespace cavern::plugins
