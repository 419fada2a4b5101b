// CPU per filter call (thread CPU time; median and p99, microseconds, and as fractions of a 100 Hz
// and a 500 Hz control period) for the backup filter (nominal / robust, paper / sound law, at T =
// 1, 1.5 and 2 s; robust with horizon_end settled at T <= 1.5 s; robust with the sampled
// closed-loop tube at T = 1.5 s; sound nominal with flown_margin_per_m 0.1), cbf_qp, gatekeeper and
// geofence. `cavern bench filters` runs this executable
// (build/bin/cavern_bench_filters); single thread.
//
// Workload: quadrotor16 flying at up to 5 m/s at a wall, states recorded from a closed loop
// with the nominal backup filter (so the calls include the braking phase next to the wall);
// cloud: the wall x = 12 m and the floor z = 0 sampled every 0.1 m (~16.5k points) in the
// engine's own obstacle index (cavern::Obstacles: nanoflann KD-tree, exact box distance by a
// pruned descent), so the queries cost what they cost in a run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>

#include "filter_test_util.hpp"
#include "filters/backup/backup_filter.hpp"
#include "filters/cbf_qp/cbf_qp.hpp"
#include "filters/gatekeeper/gatekeeper.hpp"
#include "filters/geofence/geofence.hpp"
#include "world/obstacles.hpp"

namespace {

using namespace cavern;
using namespace cavern::test;

std::vector<double> scene_points() {
  std::vector<double> p;
  for (double y = -5; y <= 5 + 1e-9; y += 0.1)
    for (double z = 0; z <= 4 + 1e-9; z += 0.1) p.insert(p.end(), {12.0, y, z});
  for (double x = 0; x <= 12 + 1e-9; x += 0.1)
    for (double y = -5; y <= 5 + 1e-9; y += 0.1) p.insert(p.end(), {x, y, 0.0});
  return p;
}

struct World {
  QuadOwned quad;
  StopHoverOwned stop;
  Obstacles cloud;
  std::vector<std::vector<double>> states;
  const cavern_uncertainty unc{0.05, 0.05, 0.5 * M_PI / 180, 1.0 * M_PI / 180, 1.0};
  filters::Predictor predictor() {
    return {VehicleRef(vehicle_ref(quad)), BackupRef(backup_ref(stop))};
  }
  World() {
    cloud.set_points(scene_points());
    filters::BackupFilter f(filters::BackupParams{}, predictor(), unc, 0.01);
    Plant plant(vehicle_ref(quad), 0.001, 0.01);
    const double p0[3] = {0, 0, 1.5};
    quad.model().hover_state(p0, 0.0, plant.x().data());
    const double v_in[4] = {5, 0, 0, 0};
    for (int k = 0; k < 600; ++k) {
      cavern_filter_input in{k * 0.01, plant.x().data(), 16, v_in, &cloud.abi()};
      cavern_filter_output out = fresh_output();
      f.filter(in, out);
      plant.step(out.v_safe);
      if (k % 2 == 0) states.push_back(plant.x());
    }
  }
};

World& world() {
  static World w;
  return w;
}

template <class F>
void measure(benchmark::State& state, F& filter) {
  World& w = world();
  const double v_in[4] = {5, 0, 0, 0};
  std::vector<double> us;
  size_t i = 0;
  for (auto _ : state) {
    const auto& x = w.states[i++ % w.states.size()];
    cavern_filter_input in{0.0, x.data(), 16, v_in, &w.cloud.abi()};
    cavern_filter_output out = fresh_output();
    // Thread CPU time: robust to other processes sharing the cores.
    timespec t0{}, t1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    filter.filter(in, out);
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
    benchmark::DoNotOptimize(out.v_safe[0]);
    us.push_back(1e6 * static_cast<double>(t1.tv_sec - t0.tv_sec) +
                 1e-3 * static_cast<double>(t1.tv_nsec - t0.tv_nsec));
  }
  std::sort(us.begin(), us.end());
  const double p50 = us[us.size() / 2];
  const double p99 = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  state.counters["p50_us"] = p50;
  state.counters["p99_us"] = p99;
  state.counters["p50_of_100Hz"] = p50 / 10000.0;
  state.counters["p99_of_100Hz"] = p99 / 10000.0;
  state.counters["p50_of_500Hz"] = p50 / 2000.0;
  state.counters["p99_of_500Hz"] = p99 / 2000.0;
}

void BM_Backup(benchmark::State& state, bool robust, bool sound, double T, bool settled = false,
               const char* tube = "interval", double flown_margin_per_m = 0.0) {
  filters::BackupParams p;
  p.flown_margin_per_m = flown_margin_per_m;
  p.robust = robust;
  p.tube = tube;
  p.mode = sound ? "sound" : "paper";
  p.horizon_s = T;
  if (settled) p.horizon_end = "settled";
  p.traj_every = 0;
  filters::BackupFilter f(p, world().predictor(), world().unc, 0.01);
  measure(state, f);
}
void BM_CbfQp(benchmark::State& state) {
  filters::CbfQp f(filters::CbfQp::Params{}, 0.25);
  measure(state, f);
}
void BM_Gatekeeper(benchmark::State& state) {
  filters::Gatekeeper::Params p;
  p.traj_every = 0;
  filters::Gatekeeper f(p, world().predictor(), 0.01);
  measure(state, f);
}
void BM_Geofence(benchmark::State& state) {
  filters::Geofence f(filters::Geofence::Params{}, 0.25);
  measure(state, f);
}

}  // namespace

BENCHMARK_CAPTURE(BM_Backup, nominal_T1, false, false, 1.0);
BENCHMARK_CAPTURE(BM_Backup, nominal_T1_5, false, false, 1.5);
BENCHMARK_CAPTURE(BM_Backup, nominal_T2, false, false, 2.0);
BENCHMARK_CAPTURE(BM_Backup, robust_T1, true, false, 1.0);
BENCHMARK_CAPTURE(BM_Backup, robust_T1_5, true, false, 1.5);
BENCHMARK_CAPTURE(BM_Backup, robust_T2, true, false, 2.0);
BENCHMARK_CAPTURE(BM_Backup, robust_settled_T1_5, true, false, 1.5, true);
BENCHMARK_CAPTURE(BM_Backup, robust_sampled_T1_5, true, false, 1.5, false, "sampled");
BENCHMARK_CAPTURE(BM_Backup, sound_nominal_T1_5, false, true, 1.5);
BENCHMARK_CAPTURE(BM_Backup, sound_nominal_flown_T1_5, false, true, 1.5, false, "interval", 0.1);
BENCHMARK_CAPTURE(BM_Backup, sound_robust_T1_5, true, true, 1.5);
BENCHMARK(BM_CbfQp);
BENCHMARK(BM_Gatekeeper);
BENCHMARK(BM_Geofence);

BENCHMARK_MAIN();
