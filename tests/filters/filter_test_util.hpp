// Test helpers for the filter suites: plugin model classes exposed as ABI references without
// dlopen, a brute-force point cloud with the cavern_obstacles queries, and a small
// closed-loop simulator (plant RK4 at physics_dt, controller held over each control period,
// as the engine's run loop does).
#ifndef CAVERN_TESTS_FILTERS_UTIL_HPP
#define CAVERN_TESTS_FILTERS_UTIL_HPP

#include <algorithm>
#include <cavern/sdk.hpp>
#include <cmath>
#include <memory>
#include <numeric>
#include <vector>

#include "backups/stop_hover/stop_hover.hpp"
#include "vehicles/point_mass/point_mass_model.hpp"
#include "vehicles/quadrotor16/quadrotor16_model.hpp"

namespace cavern::test {

// A model class C (vehicle or backup methods) behind the C ABI, owned here.
template <int Kind, class C>
class Owned {
 public:
  explicit Owned(C c = C()) { inst_.obj = std::make_unique<C>(std::move(c)); }
  void* self() { return &inst_; }
  C& model() { return *inst_.obj; }
  auto vt() const { return sdk::Vtable<Kind, C>::get(); }

 private:
  sdk::Instance<C> inst_;
};

using QuadOwned = Owned<CAVERN_KIND_VEHICLE, plugins::Quadrotor16Model>;
using PointMassOwned = Owned<CAVERN_KIND_VEHICLE, plugins::PointMassModel>;
using StopHoverOwned = Owned<CAVERN_KIND_BACKUP, plugins::StopHover>;

template <class O>
cavern_vehicle_ref vehicle_ref(O& o) {
  return cavern_vehicle_ref{o.self(), o.vt()};
}
inline cavern_backup_ref backup_ref(StopHoverOwned& o) {
  return cavern_backup_ref{o.self(), o.vt()};
}

// Brute-force point cloud (exact queries).
class Cloud {
 public:
  Cloud() { refresh(); }
  explicit Cloud(std::vector<double> pts) : pts_(std::move(pts)) { refresh(); }
  const cavern_obstacles* abi() const { return &abi_; }
  const std::vector<double>& points() const { return pts_; }
  size_t size() const { return pts_.size() / 3; }

  // A square patch of the plane x = x0: points every `spacing` on [y0-half, y0+half] x
  // [z0-half, z0+half].
  static Cloud wall_x(double x0, double y0, double z0, double half, double spacing) {
    std::vector<double> p;
    const int n = static_cast<int>(std::round(2 * half / spacing));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        p.push_back(x0);
        p.push_back(y0 - half + i * spacing);
        p.push_back(z0 - half + j * spacing);
      }
    return Cloud(std::move(p));
  }

  // A passage: the patches x = -w and x = +w (as wall_x), the -w one first.
  static Cloud passage_x(double w, double y0, double z0, double half, double spacing) {
    std::vector<double> p = wall_x(-w, y0, z0, half, spacing).points();
    const std::vector<double> q = wall_x(w, y0, z0, half, spacing).points();
    p.insert(p.end(), q.begin(), q.end());
    return Cloud(std::move(p));
  }

  double nearest(const double* q, size_t* idx) const {
    double best = INFINITY;
    size_t bi = 0;
    for (size_t i = 0; i < size(); ++i) {
      const double* o = &pts_[3 * i];
      const double d = sq(o[0] - q[0]) + sq(o[1] - q[1]) + sq(o[2] - q[2]);
      if (d < best) {
        best = d;
        bi = i;
      }
    }
    if (idx) *idx = bi;
    return std::sqrt(best);
  }
  double box_distance(const double* lo, const double* hi) const {
    double best = INFINITY;
    for (size_t i = 0; i < size(); ++i) {
      const double* o = &pts_[3 * i];
      double d = 0;
      for (int a = 0; a < 3; ++a) {
        const double e = std::max({lo[a] - o[a], 0.0, o[a] - hi[a]});
        d += e * e;
      }
      best = std::min(best, d);
    }
    return std::sqrt(best);
  }
  std::vector<size_t> sorted(const double* q) const {
    std::vector<size_t> idx(size());
    std::iota(idx.begin(), idx.end(), size_t{0});
    auto d2 = [&](size_t i) {
      const double* o = &pts_[3 * i];
      return sq(o[0] - q[0]) + sq(o[1] - q[1]) + sq(o[2] - q[2]);
    };
    std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return d2(a) < d2(b); });
    return idx;
  }

 private:
  static double sq(double v) { return v * v; }
  void refresh() {
    abi_.ctx = this;
    abi_.count = size();
    abi_.points = pts_.data();
    abi_.nearest = [](void* c, const double* p, size_t* i) {
      return static_cast<Cloud*>(c)->nearest(p, i);
    };
    abi_.box_distance = [](void* c, const double* lo, const double* hi) {
      return static_cast<Cloud*>(c)->box_distance(lo, hi);
    };
    abi_.within = [](void* c, const double* p, double r, size_t* out, size_t max_out) {
      const Cloud* cl = static_cast<Cloud*>(c);
      size_t count = 0;
      for (size_t i : cl->sorted(p)) {
        const double* o = &cl->pts_[3 * i];
        if (std::sqrt(sq(o[0] - p[0]) + sq(o[1] - p[1]) + sq(o[2] - p[2])) > r) break;
        if (count < max_out) out[count] = i;
        ++count;
      }
      return count;
    };
    abi_.k_nearest = [](void* c, const double* p, size_t k, size_t* out) {
      const Cloud* cl = static_cast<Cloud*>(c);
      const auto s = cl->sorted(p);
      const size_t m = std::min(k, s.size());
      std::copy(s.begin(), s.begin() + static_cast<long>(m), out);
      return m;
    };
  }
  std::vector<double> pts_;
  cavern_obstacles abi_{};
};

// The plant loop of the engine, without sensing: RK4 at physics_dt, u = k(x, v_cmd) computed
// once per control period and held.
class Plant {
 public:
  Plant(cavern_vehicle_ref v, double physics_dt, double control_dt)
      : veh_(v), dt_(physics_dt), sub_(static_cast<int>(std::lround(control_dt / physics_dt))) {
    x_.assign(veh_.n(), 0.0);
  }
  std::vector<double>& x() { return x_; }
  const VehicleRef& vehicle() const { return veh_; }
  // One control period with v_cmd held; d is the force (N, may be null).
  void step(const double* v_cmd, const double* d = nullptr) {
    const size_t n = veh_.n();
    std::vector<double> u(veh_.m()), k1(n), k2(n), k3(n), k4(n), xs(n);
    static constexpr double kZero[3] = {0, 0, 0};
    if (!d) d = kZero;
    veh_.controller(x_.data(), v_cmd, u.data());
    for (int s = 0; s < sub_; ++s) {
      veh_.dynamics(x_.data(), u.data(), d, k1.data());
      for (size_t i = 0; i < n; ++i) xs[i] = x_[i] + 0.5 * dt_ * k1[i];
      veh_.dynamics(xs.data(), u.data(), d, k2.data());
      for (size_t i = 0; i < n; ++i) xs[i] = x_[i] + 0.5 * dt_ * k2[i];
      veh_.dynamics(xs.data(), u.data(), d, k3.data());
      for (size_t i = 0; i < n; ++i) xs[i] = x_[i] + dt_ * k3[i];
      veh_.dynamics(xs.data(), u.data(), d, k4.data());
      for (size_t i = 0; i < n; ++i) x_[i] += dt_ / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
      veh_.normalize(x_.data());
    }
  }

 private:
  VehicleRef veh_;
  double dt_;
  int sub_;
  std::vector<double> x_;
};

inline cavern_filter_output fresh_output(std::vector<cavern_traj_sample>* traj = nullptr) {
  cavern_filter_output o{};
  for (double& v : o.v_safe) v = NAN;
  o.h_T = NAN;
  o.lambda = NAN;
  o.backup_active = -1;
  if (traj) {
    o.traj = traj->data();
    o.traj_capacity = static_cast<uint32_t>(traj->size());
  }
  return o;
}

}  // namespace cavern::test

#endif
