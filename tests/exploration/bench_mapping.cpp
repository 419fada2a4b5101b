// Mapping CPU per scan and per simulated second: each insert policy of the frontier explorer
// against plain OctoMap insertPointCloud of the full scan ("full"), on the same sequence of
// 28,800-ray scans (16 channels x 1800 steps, 10 Hz) taken while flying at 5 m/s down a
// 4 x 4 m tunnel with side chambers, at 0.2 m. Each benchmark inserts the same 40 scans into a
// fresh map (the map warms up as in a run). Counters: ms_per_scan, cpu_per_sim_s (mapping
// core-seconds per simulated second at 10 scans/s), rays traced and cells updated per scan.
//   build-expl/bin/cavern_bench_mapping --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include "exploration/synthetic_world.hpp"
#include "planners/frontier_explorer/frontiers.hpp"
#include "planners/frontier_explorer/octo_map.hpp"

namespace cavern::explore {
namespace {

const std::vector<test::SyntheticScan>& scans() {
  static const std::vector<test::SyntheticScan> s = [] {
    test::World w{{test::Box{{0, 0, 0}, {200, 4, 4}}, test::Box{{20, -6, 0}, {30, 10, 6}},
                   test::Box{{50, -6, -1}, {58, 12, 5}}, test::Box{{80, 0, 0}, {84, 20, 4}}}};
    std::vector<test::SyntheticScan> v;
    for (int i = 0; i < 40; ++i) {
      const Vec3 o0{2 + 0.5 * i, 2, 2}, o1{2.5 + 0.5 * i, 2, 2};
      v.push_back(test::make_scan(w, o0, o1, 1800, 100));
    }
    return v;
  }();
  return s;
}

void run(benchmark::State& state, const std::string& policy, double max_range, double miss_range,
         bool frontiers) {
  const auto& sc = scans();
  double cpu = 0, rays = 0, cells = 0;
  size_t n = 0;
  for (auto _ : state) {
    MapParams p;
    p.policy = policy;
    p.insert_max_range_m = max_range;
    p.miss_range_m = miss_range;
    OctoMapper m(p);
    Frontiers f;
    for (const auto& s : sc) {
      const double c0 = thread_cpu_s();
      auto st = m.insert(s.scan());
      if (frontiers) f.update(m, m.take_changed());
      cpu += thread_cpu_s() - c0;
      rays += static_cast<double>(st.rays);
      cells += static_cast<double>(st.free_cells + st.occ_cells);
      ++n;
    }
    benchmark::DoNotOptimize(m.num_nodes());
  }
  const double dn = static_cast<double>(n);
  state.counters["ms_per_scan"] = 1e3 * cpu / dn;
  state.counters["cpu_per_sim_s"] = 10 * cpu / dn;
  state.counters["rays"] = rays / dn;
  state.counters["cells"] = cells / dn;
}

void BM_full(benchmark::State& s) { run(s, "full", 30, 0, false); }
void BM_dedup(benchmark::State& s) { run(s, "dedup", 30, 0, false); }
void BM_dedup_r20(benchmark::State& s) { run(s, "dedup", 20, 0, false); }
void BM_dedup_r20_miss10(benchmark::State& s) { run(s, "dedup", 20, 10, false); }
void BM_early_r20_miss10(benchmark::State& s) { run(s, "early", 20, 10, false); }
void BM_dedup_r20_miss10_frontiers(benchmark::State& s) { run(s, "dedup", 20, 10, true); }
void BM_early_r20_miss10_frontiers(benchmark::State& s) { run(s, "early", 20, 10, true); }
void BM_early_r12_miss8_frontiers(benchmark::State& s) { run(s, "early", 12, 8, true); }

BENCHMARK(BM_full)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_dedup)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_dedup_r20)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_dedup_r20_miss10)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_early_r20_miss10)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_dedup_r20_miss10_frontiers)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_early_r20_miss10_frontiers)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_early_r12_miss8_frontiers)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace cavern::explore

BENCHMARK_MAIN();
