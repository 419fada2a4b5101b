// CPU per filter call (thread CPU time; median and p99, microseconds, and as fractions of a 100 Hz
// and a 500 Hz control period) for the backup filter (nominal / robust, paper / sound law, at T =
// 1, 1.5 and 2 s), cbf_qp, gatekeeper and geofence. `cavern bench filters` runs this executable
// (build/bin/cavern_bench_filters); single thread.
//
// Workload: quadrotor16 flying at up to 5 m/s at a wall, states recorded from a closed loop
// with the nominal backup filter (so the calls include the braking phase next to the wall);
// cloud: the wall x = 12 m and the floor z = 0 sampled every 0.1 m (~20k points) in a
// nanoflann KD-tree (box_distance exact: nearest to the box centre, then a radius search).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <nanoflann.hpp>

#include "filter_test_util.hpp"
#include "filters/backup/backup_filter.hpp"
#include "filters/cbf_qp/cbf_qp.hpp"
#include "filters/gatekeeper/gatekeeper.hpp"
#include "filters/geofence/geofence.hpp"

namespace {

using namespace cavern;
using namespace cavern::test;

class KdCloud {
 public:
  explicit KdCloud(std::vector<double> pts)
      : pts_(std::move(pts)), tree_(3, *this, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree_.buildIndex();
    abi_.ctx = this;
    abi_.count = kdtree_get_point_count();
    abi_.points = pts_.data();
    abi_.nearest = [](void* c, const double* p, size_t* i) {
      return static_cast<KdCloud*>(c)->nearest(p, i);
    };
    abi_.box_distance = [](void* c, const double* lo, const double* hi) {
      return static_cast<KdCloud*>(c)->box_distance(lo, hi);
    };
    abi_.within = nullptr;
    abi_.k_nearest = [](void* c, const double* p, size_t k, size_t* out) {
      auto* s = static_cast<KdCloud*>(c);
      std::vector<double> d(k);
      return s->tree_.knnSearch(p, k, out, d.data());
    };
  }
  const cavern_obstacles* abi() const { return &abi_; }
  size_t kdtree_get_point_count() const { return pts_.size() / 3; }
  double kdtree_get_pt(size_t i, size_t d) const { return pts_[3 * i + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
  double nearest(const double* p, size_t* idx) const {
    size_t i = 0;
    double d2 = 0;
    tree_.knnSearch(p, 1, &i, &d2);
    if (idx) *idx = i;
    return std::sqrt(d2);
  }
  double box_distance(const double* lo, const double* hi) const {
    double c[3], hd2 = 0;
    for (int a = 0; a < 3; ++a) {
      c[a] = 0.5 * (lo[a] + hi[a]);
      hd2 += 0.25 * (hi[a] - lo[a]) * (hi[a] - lo[a]);
    }
    const double r = nearest(c, nullptr) + std::sqrt(hd2);
    std::vector<std::pair<size_t, double>> hits;
    tree_.radiusSearch(c, r * r * (1 + 1e-12), hits, nanoflann::SearchParams(32, 0, false));
    double best = INFINITY;
    for (const auto& h : hits) {
      const double* o = &pts_[3 * h.first];
      double d = 0;
      for (int a = 0; a < 3; ++a) {
        const double e = std::max({lo[a] - o[a], 0.0, o[a] - hi[a]});
        d += e * e;
      }
      best = std::min(best, d);
    }
    return std::sqrt(best);
  }

 private:
  std::vector<double> pts_;
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, KdCloud>,
                                                   KdCloud, 3, size_t>;
  Tree tree_;
  cavern_obstacles abi_{};
};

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
  KdCloud cloud{scene_points()};
  std::vector<std::vector<double>> states;
  const cavern_uncertainty unc{0.05, 0.05, 0.5 * M_PI / 180, 1.0 * M_PI / 180, 1.0};
  filters::Predictor predictor() {
    return {VehicleRef(vehicle_ref(quad)), BackupRef(backup_ref(stop))};
  }
  World() {
    filters::BackupFilter f(filters::BackupParams{}, predictor(), unc, 0.01);
    Plant plant(vehicle_ref(quad), 0.001, 0.01);
    const double p0[3] = {0, 0, 1.5};
    quad.model().hover_state(p0, 0.0, plant.x().data());
    const double v_in[4] = {5, 0, 0, 0};
    for (int k = 0; k < 600; ++k) {
      cavern_filter_input in{k * 0.01, plant.x().data(), 16, v_in, cloud.abi()};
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
    cavern_filter_input in{0.0, x.data(), 16, v_in, w.cloud.abi()};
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

void BM_Backup(benchmark::State& state, bool robust, bool sound, double T) {
  filters::BackupParams p;
  p.robust = robust;
  p.mode = sound ? "sound" : "paper";
  p.horizon_s = T;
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
BENCHMARK_CAPTURE(BM_Backup, sound_nominal_T1_5, false, true, 1.5);
BENCHMARK_CAPTURE(BM_Backup, sound_robust_T1_5, true, true, 1.5);
BENCHMARK(BM_CbfQp);
BENCHMARK(BM_Gatekeeper);
BENCHMARK(BM_Geofence);

BENCHMARK_MAIN();
