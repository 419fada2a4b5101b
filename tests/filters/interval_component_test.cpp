// The optional vehicle hook dynamics_interval_component (plugin_abi.h) and its use by the
// interval flow's face bounds:
//  - quadrotor16's component i is bit-identical to component i of its dynamics_interval on
//    random boxes, for every i, with and without integral action, in any call order (its f
//    caches the interval sin/cos of the last angle box);
//  - integrate_interval gives bit-identical boxes with the hook and with the hook hidden (an
//    ABI 1.0-sized vtable, or a NULL slot), and only the hook path calls it;
//  - a vehicle class without the method gets a NULL slot.
// And the optional hook scalar_component_step (quadrotor16's rotor speeds):
//  - on random rotor boxes, voltages and steps it encloses the exact scalar flow (a long
//    double RK4 reference of the end points and of interior points), where the same check
//    catches a step without the Taylor remainder;
//  - it is narrower than the generic first-order step in a transient;
//  - the interval flow uses it for the four rotor speeds (and then needs no face bound).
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
  // The component hook alone (an ABI 1.1-sized vtable: no scalar_component_step, which would
  // replace the face bounds); then the same vehicle behind an ABI 1.0-sized vtable, and
  // behind one whose component slot is NULL.
  cavern_vehicle_vtable v11 = *q.vt();
  v11.vtable_size = CAVERN_VEHICLE_VTABLE_SIZE_1_1;
  const Predictor with(VehicleRef(cavern_vehicle_ref{q.self(), &v11}), BackupRef(backup_ref(bk)));
  ASSERT_TRUE(with.vehicle().has_dynamics_interval_component());
  ASSERT_FALSE(with.vehicle().has_scalar_component_step());
  cavern_vehicle_vtable old = *q.vt(), null_slot = *q.vt();
  old.vtable_size = CAVERN_VEHICLE_VTABLE_SIZE_1_0;
  null_slot.dynamics_interval_component = nullptr;
  null_slot.scalar_component_step = nullptr;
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

// The exact flow of one rotor speed under a held voltage: RK4 in long double (the scalar ODE
// is smooth; 4000 steps put its error far below a double's ulp at these magnitudes). Also
// the range of the solution over the step (sampled at the RK4 nodes).
struct RotorRef {
  long double end, lo, hi;
};
RotorRef rotor_reference(const plugins::Quadrotor16Params& p, double w0, double v, double h) {
  auto g = [&](long double w) {
    const long double current = (v - w / p.kv_radps_per_v) / p.resistance_ohm;
    return (current / p.kv_radps_per_v - p.kt * w * w) / p.rotor_inertia_kgm2;
  };
  const int steps = 4000;
  const long double dt = h / steps;
  long double w = w0, lo = w0, hi = w0;
  for (int k = 0; k < steps; ++k) {
    const long double k1 = g(w), k2 = g(w + dt / 2 * k1), k3 = g(w + dt / 2 * k2),
                      k4 = g(w + dt * k3);
    w += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    lo = std::min(lo, w);
    hi = std::max(hi, w);
  }
  return {w, lo, hi};
}

using StepFn = bool (*)(const plugins::Quadrotor16Model&, size_t, const IntervalRaw&,
                        const IntervalRaw&, const double*, double, IntervalRaw&);

// Random rotor boxes (speeds 0..900 rad/s, widths 0..20 rad/s), voltages 0..11.1 V and steps
// 1..10 ms; `range` is the reference's range of the end points' solutions, widened by 1e-6
// relative (a valid a priori enclosure: interior solutions lie between the end points').
// Returns how many reference values (end points and two interior points) fall outside the
// step's box, and the mean of (box width - exact width) in rad/s.
int check_rotor_steps(StepFn step, int cases, unsigned seed, double* mean_excess) {
  plugins::Quadrotor16Model model;
  const plugins::Quadrotor16Params p;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int escapes = 0;
  double excess = 0;
  for (int c = 0; c < cases; ++c) {
    const size_t i = 12 + c % 4;
    double u[4] = {0, 0, 0, 0};
    u[i - 12] = 11.1 * unit(rng);
    const double a = 900 * unit(rng);
    const double width = c % 5 == 0 ? 0.0 : 20 * unit(rng) * unit(rng);
    const double b = a + width;
    const double h = 0.001 + 0.009 * unit(rng);
    const double mids[2] = {a + width * unit(rng), a + width * unit(rng)};
    const RotorRef ra = rotor_reference(p, a, u[i - 12], h),
                   rb = rotor_reference(p, b, u[i - 12], h);
    const long double rlo = std::min(ra.lo, rb.lo), rhi = std::max(ra.hi, rb.hi);
    const double pad = 1e-6 * static_cast<double>(rhi - rlo) + 1e-9 * static_cast<double>(rhi);
    IntervalRaw out;
    {
      RoundingGuard guard;
      const IntervalRaw range(static_cast<double>(rlo) - pad, static_cast<double>(rhi) + pad);
      if (!step(model, i, IntervalRaw(a, b), range, u, h, out)) {
        ADD_FAILURE() << "component " << i << " not handled";
        return -1;
      }
    }
    auto inside = [&](long double x) { return out.lower() <= x && x <= out.upper(); };
    escapes += !inside(ra.end) + !inside(rb.end);
    for (const double m : mids) escapes += !inside(rotor_reference(p, m, u[i - 12], h).end);
    excess += (out.upper() - out.lower()) - static_cast<double>(rb.end - ra.end);
  }
  if (mean_excess) *mean_excess = excess / cases;
  return escapes;
}

TEST(ScalarComponentStep, QuadrotorRotorStepEnclosesTheExactFlowAndBeatsFirstOrder) {
  double hook = 0, first = 0;
  const int esc = check_rotor_steps(
      [](const plugins::Quadrotor16Model& m, size_t i, const IntervalRaw& x0,
         const IntervalRaw& range, const double* u, double h,
         IntervalRaw& out) { return m.scalar_component_step(i, x0, range, u, h, out); },
      600, 21, &hook);
  EXPECT_EQ(esc, 0);
  // The interval flow's generic step on the same inputs: x0 + h f_i(range).
  const int esc_first = check_rotor_steps(
      [](const plugins::Quadrotor16Model& m, size_t i, const IntervalRaw& x0,
         const IntervalRaw& range, const double* u, double h, IntervalRaw& out) {
        const IntervalRaw zero[3] = {IntervalRaw(0.0), IntervalRaw(0.0), IntervalRaw(0.0)};
        IntervalRaw x[16];
        x[i] = range;
        out = x0 + IntervalRaw(h) * m.dynamics_interval_component(i, x, u, zero);
        return true;
      },
      600, 21, &first);
  EXPECT_EQ(esc_first, 0);
  std::printf("rotor step, mean width beyond the exact one: %.4f rad/s (first order: %.4f)\n", hook,
              first);
  EXPECT_LT(hook, first / 4);
}

// The same check catches a step that drops the Taylor remainder (Euler from the end points).
TEST(ScalarComponentStep, TheCheckCatchesAStepWithoutTheRemainder) {
  const int esc = check_rotor_steps(
      [](const plugins::Quadrotor16Model& m, size_t i, const IntervalRaw& x0, const IntervalRaw&,
         const double* u, double h, IntervalRaw& out) {
        const IntervalRaw zero[3] = {IntervalRaw(0.0), IntervalRaw(0.0), IntervalRaw(0.0)};
        IntervalRaw x[16];
        x[i] = IntervalRaw(x0.lower());
        const IntervalRaw lo = x[i] + IntervalRaw(h) * m.dynamics_interval_component(i, x, u, zero);
        x[i] = IntervalRaw(x0.upper());
        const IntervalRaw hi = x[i] + IntervalRaw(h) * m.dynamics_interval_component(i, x, u, zero);
        out = IntervalRaw(lo.lower(), hi.upper());
        return true;
      },
      400, 22, nullptr);
  EXPECT_GT(esc, 100);
}

TEST(ScalarComponentStep, OnlyTheRotorSpeedsAreScalar) {
  plugins::Quadrotor16Model model(integral_params());
  const double u[7] = {5, 5, 5, 5, 0.1, 0.1, 0.1};
  RoundingGuard guard;
  for (size_t i = 0; i < 19; ++i) {
    IntervalRaw out(-7.0, -7.0);
    const bool handled =
        model.scalar_component_step(i, IntervalRaw(400, 401), IntervalRaw(390, 410), u, 0.01, out);
    EXPECT_EQ(handled, i >= 12 && i < 16) << i;
    if (!handled) {
      EXPECT_EQ(out.lower(), -7.0);
    }
  }
}

// In a braking transient from 5 m/s the hook (default) against the face bounds (the scalar
// slot hidden): the rotor boxes are narrower and so are the position boxes; the hook is
// called 4 times per enclosure step and no face bound is evaluated.
TEST(ScalarComponentStep, FlowUsesItForTheRotorsAndIsTighter) {
  QuadOwned q;
  StopHoverOwned bk;
  const double fly[4] = {5, 0, 0, 0};
  const auto x = flown_state(q, fly, 150);
  cavern_vehicle_vtable hidden = *q.vt();
  hidden.scalar_component_step = nullptr;
  const Predictor with(VehicleRef(vehicle_ref(q)), BackupRef(backup_ref(bk)));
  const Predictor without(VehicleRef(cavern_vehicle_ref{q.self(), &hidden}),
                          BackupRef(backup_ref(bk)));
  ASSERT_TRUE(with.vehicle().has_scalar_component_step());
  for (const int subs : {2, 3}) {
    NominalTrajectory nom;
    with.integrate(x.data(), nullptr, 0.0, 1.5, 0.01, nom);
    const IntervalFlowConfig cfg = robust_config(with, x, 1.5, 1.0, subs);
    IntervalFlow a, b;
    filters::integrate_interval(with, nom, x.data(), cfg, a);
    filters::integrate_interval(without, nom, x.data(), cfg, b);
    ASSERT_TRUE(a.ok);
    ASSERT_TRUE(b.ok);
    EXPECT_EQ(a.scalar_steps, static_cast<int>(4 * subs * nom.steps));
    EXPECT_EQ(a.component_evals, 0);
    EXPECT_EQ(b.scalar_steps, 0);
    EXPECT_GT(b.component_evals, 0);
    auto width = [](const cavern_interval& v) { return v.hi - v.lo; };
    for (size_t i = 12; i < 16; ++i) EXPECT_LT(width(a.final_box[i]), width(b.final_box[i])) << i;
    const size_t k = nom.steps * 6;
    for (int ax = 0; ax < 3; ++ax)
      EXPECT_LE(a.point_box[k + 3 + ax] - a.point_box[k + ax],
                b.point_box[k + 3 + ax] - b.point_box[k + ax])
          << "axis " << ax << ", " << subs << " substeps";
    std::printf(
        "braking from 5 m/s, %d substeps: final x width %.3f m with the hook, %.3f m "
        "with face bounds\n",
        subs, a.point_box[k + 3] - a.point_box[k], b.point_box[k + 3] - b.point_box[k]);
  }
}

}  // namespace
}  // namespace cavern::test
