// The optional vehicle hook dynamics_interval_component (plugin_abi.h) and its use by the
// interval flow's face bounds:
//  - quadrotor16's component i is bit-identical to component i of its dynamics_interval on
//    random boxes, for every i, with and without integral action, in any call order (its f
//    caches the interval sin/cos of the last angle box);
//  - integrate_interval gives bit-identical boxes with the hook and with the hook hidden (an
//    ABI 1.0-sized vtable, or a NULL slot), and only the hook path calls it;
//  - a vehicle class without the method gets a NULL slot.
// Compiled with -frounding-math (INTERVAL_SOURCES): it holds RoundingGuards.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <random>

#include "filter_test_util.hpp"
#include "filters/backup/interval_flow.hpp"
#include "filters/backup/prediction.hpp"

namespace cavern::test {
namespace {

using filters::IntervalFlow;
using filters::IntervalFlowConfig;
using filters::NominalTrajectory;
using filters::Predictor;
using filters::StateRole;

bool same_bits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}
bool same_bits(const cavern_interval& a, const cavern_interval& b) {
  return same_bits(a.lo, b.lo) && same_bits(a.hi, b.hi);
}

plugins::Quadrotor16Params integral_params() {
  plugins::Quadrotor16Params p;
  p.gain_v_i = 0.3;
  p.gain_vz_i = 1.5;
  return p;
}

// A state after 1 s of flying with v_des, from hover at yaw 0.3.
std::vector<double> flown_state(QuadOwned& q, const double* v_des, int ticks) {
  Plant plant(vehicle_ref(q), 0.001, 0.01);
  const double p0[3] = {0, 0, 1.5};
  q.model().hover_state(p0, 0.3, plant.x().data());
  for (int i = 0; i < ticks; ++i) plant.step(v_des);
  return plant.x();
}

void check_components_on_random_boxes(QuadOwned& q, unsigned seed) {
  const auto* vt = q.vt();
  ASSERT_NE(vt->dynamics_interval_component, nullptr);
  ASSERT_TRUE(CAVERN_VTABLE_HAS(vt, cavern_vehicle_vtable, dynamics_interval_component));
  cavern_vehicle_info info{};
  ASSERT_EQ(vt->info(q.self(), &info), 0);
  const size_t n = info.state_dim, m = info.input_dim;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), unit(0.0, 1.0);
  const double widths[] = {0.0, 1e-9, 1e-4, 1e-2, 0.2};
  const int kBoxes = 400;
  int mismatches = 0;
  for (int b = 0; b < kBoxes; ++b) {
    // Centre: a random state in the flight envelope.
    double c[CAVERN_MAX_STATE];
    for (int a = 0; a < 3; ++a) {
      c[a] = 10 * uni(rng);
      c[3 + a] = 5 * uni(rng);
      c[9 + a] = 2 * uni(rng);
    }
    c[6] = 0.6 * uni(rng);
    c[7] = 0.6 * uni(rng);
    c[8] = M_PI * uni(rng);
    for (int r = 0; r < 4; ++r) c[12 + r] = 200 + 600 * unit(rng);
    for (size_t i = 16; i < n; ++i) c[i] = 0.3 * uni(rng);
    const double w = widths[b % 5];
    cavern_interval x[CAVERN_MAX_STATE], d[3];
    for (size_t i = 0; i < n; ++i) {
      const double wi = w * (1.0 + std::fabs(c[i])) * unit(rng);
      x[i] = {c[i] - wi, c[i] + wi};
    }
    const double f = b % 3 == 0 ? 0.0 : 1.0 + unit(rng);
    for (auto& di : d) di = {-f, f * unit(rng)};
    double u[CAVERN_MAX_INPUT];
    for (size_t j = 0; j < 4; ++j) u[j] = 11.1 * unit(rng);
    for (size_t j = 4; j < m; ++j) u[j] = 0.5 * uni(rng);

    cavern_interval full[CAVERN_MAX_STATE], comp[CAVERN_MAX_STATE];
    {
      RoundingGuard guard;
      // Alternate the call order, so that the components meet both a fresh and a stale trig
      // cache in f.
      const bool full_first = b % 2 == 0;
      if (full_first) {
        ASSERT_EQ(vt->dynamics_interval(q.self(), x, u, d, full), 0);
      }
      for (size_t k = 0; k < n; ++k) {
        const size_t i = full_first ? n - 1 - k : k;
        ASSERT_EQ(
            vt->dynamics_interval_component(q.self(), static_cast<uint32_t>(i), x, u, d, &comp[i]),
            0);
      }
      if (!full_first) {
        ASSERT_EQ(vt->dynamics_interval(q.self(), x, u, d, full), 0);
      }
    }
    for (size_t i = 0; i < n; ++i)
      if (!same_bits(full[i], comp[i]) && ++mismatches <= 5)
        ADD_FAILURE() << "box " << b << " component " << i << ": [" << comp[i].lo << ", "
                      << comp[i].hi << "] vs dynamics_interval [" << full[i].lo << ", "
                      << full[i].hi << "]";
  }
  EXPECT_EQ(mismatches, 0);
  // Out of range: an error, not a read past the state.
  cavern_interval x[CAVERN_MAX_STATE] = {}, d[3] = {}, out{};
  const double u[CAVERN_MAX_INPUT] = {};
  RoundingGuard guard;
  EXPECT_NE(vt->dynamics_interval_component(q.self(), static_cast<uint32_t>(n), x, u, d, &out), 0);
  EXPECT_NE(std::string(vt->last_error(q.self())).find("no component"), std::string::npos);
}

TEST(IntervalComponent, Quadrotor16ComponentEqualsDynamicsIntervalOnRandomBoxes) {
  QuadOwned q;
  check_components_on_random_boxes(q, 11);
}

TEST(IntervalComponent, Quadrotor16WithIntegralComponentEqualsDynamicsInterval) {
  QuadOwned q{plugins::Quadrotor16Model(integral_params())};
  ASSERT_EQ(q.model().state_dim(), 19);
  check_components_on_random_boxes(q, 12);
}

TEST(IntervalComponent, VehicleWithoutTheMethodHasANullSlot) {
  PointMassOwned pm;
  EXPECT_EQ(pm.vt()->vtable_size, sizeof(cavern_vehicle_vtable));
  EXPECT_EQ(pm.vt()->dynamics_interval_component, nullptr);
  EXPECT_FALSE(VehicleRef(vehicle_ref(pm)).has_dynamics_interval_component());
  QuadOwned q;
  EXPECT_TRUE(VehicleRef(vehicle_ref(q)).has_dynamics_interval_component());
  // Hidden by an older vtable size even though the slot is set in memory.
  cavern_vehicle_vtable old = *q.vt();
  old.vtable_size = CAVERN_VEHICLE_VTABLE_SIZE_1_0;
  EXPECT_FALSE(VehicleRef(cavern_vehicle_ref{q.self(), &old}).has_dynamics_interval_component());
}

// The backup filter's robust configuration for a state (halfwidths from the declared bounds).
IntervalFlowConfig robust_config(const Predictor& pred, const std::vector<double>& x, double T,
                                 double scale, int substeps) {
  IntervalFlowConfig cfg;
  cfg.max_force_n = 1.0;
  cfg.substeps = substeps;
  cfg.faces = pred.self_dependent(T + 0.01);
  cfg.halfwidth.resize(pred.n());
  const double deg = M_PI / 180;
  for (size_t i = 0; i < pred.n(); ++i) {
    switch (pred.roles()[i]) {
      case StateRole::kPosition:
        cfg.halfwidth[i] = 0.05 * scale;
        break;
      case StateRole::kVelocity:
        cfg.halfwidth[i] = 0.05 * scale;
        break;
      case StateRole::kAttitude:
        cfg.halfwidth[i] = 0.5 * deg * scale;
        break;
      case StateRole::kRate:
        cfg.halfwidth[i] = 1.0 * deg * scale;
        break;
      case StateRole::kOther:
        cfg.halfwidth[i] = 1e-3 * scale * std::fabs(x[i]);
        break;
    }
  }
  return cfg;
}

void expect_same_flow(const IntervalFlow& a, const IntervalFlow& b, const char* what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(a.ok, b.ok);
  ASSERT_EQ(a.steps, b.steps);
  ASSERT_EQ(a.point_box.size(), b.point_box.size());
  ASSERT_EQ(a.seg_box.size(), b.seg_box.size());
  ASSERT_EQ(a.final_box.size(), b.final_box.size());
  int diffs = 0;
  for (size_t k = 0; k < a.point_box.size(); ++k)
    if (!same_bits(a.point_box[k], b.point_box[k]) && ++diffs <= 3)
      ADD_FAILURE() << "point_box[" << k << "] " << a.point_box[k] << " vs " << b.point_box[k];
  for (size_t k = 0; k < a.seg_box.size(); ++k)
    if (!same_bits(a.seg_box[k], b.seg_box[k]) && ++diffs <= 6)
      ADD_FAILURE() << "seg_box[" << k << "] " << a.seg_box[k] << " vs " << b.seg_box[k];
  for (size_t i = 0; i < a.final_box.size(); ++i)
    if (!same_bits(a.final_box[i], b.final_box[i]) && ++diffs <= 9)
      ADD_FAILURE() << "final_box[" << i << "] differs";
  EXPECT_TRUE(same_bits(a.h_b_lower, b.h_b_lower));
  EXPECT_EQ(a.h_b_provided, b.h_b_provided);
  EXPECT_EQ(diffs, 0);
}

void check_flow_with_and_without_hook(QuadOwned& q) {
  StopHoverOwned bk;
  const Predictor with(VehicleRef(vehicle_ref(q)), BackupRef(backup_ref(bk)));
  ASSERT_TRUE(with.vehicle().has_dynamics_interval_component());
  // The same vehicle behind an ABI 1.0-sized vtable, and behind one whose slot is NULL.
  cavern_vehicle_vtable old = *q.vt(), null_slot = *q.vt();
  old.vtable_size = CAVERN_VEHICLE_VTABLE_SIZE_1_0;
  null_slot.dynamics_interval_component = nullptr;
  const Predictor without(VehicleRef(cavern_vehicle_ref{q.self(), &old}),
                          BackupRef(backup_ref(bk)));
  const Predictor without_null(VehicleRef(cavern_vehicle_ref{q.self(), &null_slot}),
                               BackupRef(backup_ref(bk)));
  ASSERT_FALSE(without.vehicle().has_dynamics_interval_component());
  ASSERT_FALSE(without_null.vehicle().has_dynamics_interval_component());

  const double fly[4] = {4, 1, 0.5, 0.2}, stop[4] = {0, 0, 0, 0}, climb[4] = {0, -2, 1.5, -0.5};
  const std::vector<std::vector<double>> states = {
      flown_state(q, stop, 1), flown_state(q, fly, 100), flown_state(q, fly, 30),
      flown_state(q, climb, 60)};
  int flows = 0;
  for (const auto& x : states) {
    for (const double T : {1.0, 1.5}) {
      for (const double scale : {0.0, 1.0, 4.0}) {
        for (const int subs : {1, 4}) {
          NominalTrajectory nom;
          with.integrate(x.data(), nullptr, 0.0, T, 0.01, nom);
          const IntervalFlowConfig cfg = robust_config(with, x, T, scale, subs);
          IntervalFlow a, b, c;
          filters::integrate_interval(with, nom, x.data(), cfg, a);
          filters::integrate_interval(without, nom, x.data(), cfg, b);
          filters::integrate_interval(without_null, nom, x.data(), cfg, c);
          expect_same_flow(a, b, "hidden by vtable_size");
          expect_same_flow(a, c, "NULL slot");
          if (a.ok) {
            // Two face evaluations per rotor speed and enclosure step through the hook; the
            // same number of whole evaluations without it.
            EXPECT_EQ(a.component_evals, static_cast<int>(8 * subs * nom.steps));
            EXPECT_EQ(b.component_evals, 0);
            EXPECT_EQ(b.dynamics_evals, a.dynamics_evals + a.component_evals);
            ++flows;
          }
        }
      }
    }
  }
  EXPECT_GT(flows, 0);
}

TEST(IntervalComponent, FlowBoxesAreBitIdenticalWithAndWithoutTheHook) {
  QuadOwned q;
  check_flow_with_and_without_hook(q);
}

TEST(IntervalComponent, FlowBoxesAreBitIdenticalWithAndWithoutTheHookWithIntegral) {
  QuadOwned q{plugins::Quadrotor16Model(integral_params())};
  check_flow_with_and_without_hook(q);
}

}  // namespace
}  // namespace cavern::test
