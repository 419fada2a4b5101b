// Small helpers shared by the vehicle tests: fixed-step RK4 and closed-loop simulation.
#ifndef CAVERN_TESTS_VEHICLES_SIM_UTIL_HPP
#define CAVERN_TESTS_VEHICLES_SIM_UTIL_HPP

#include <array>
#include <cmath>
#include <functional>

namespace cavern::test {

// One classic RK4 step of x' = model.dynamics(x, u, d) with u and d held.
template <class Model, size_t N>
void rk4_step(const Model& m, std::array<double, N>& x, const double* u, const double* d,
              double dt) {
  std::array<double, N> k1, k2, k3, k4, t;
  m.dynamics(x.data(), u, d, k1.data());
  for (size_t i = 0; i < N; ++i) t[i] = x[i] + 0.5 * dt * k1[i];
  m.dynamics(t.data(), u, d, k2.data());
  for (size_t i = 0; i < N; ++i) t[i] = x[i] + 0.5 * dt * k2[i];
  m.dynamics(t.data(), u, d, k3.data());
  for (size_t i = 0; i < N; ++i) t[i] = x[i] + dt * k3[i];
  m.dynamics(t.data(), u, d, k4.data());
  for (size_t i = 0; i < N; ++i) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

// Closed loop: the controller runs every control_dt (zero-order hold), RK4 at physics_dt.
// `v_des(t)` gives the command; `observe(t, x)` is called after every physics step.
template <class Model, size_t N, size_t M>
void simulate(const Model& m, std::array<double, N>& x, double duration_s, double physics_dt,
              double control_dt, const std::function<std::array<double, 4>(double)>& v_des,
              const std::function<void(double, const std::array<double, N>&)>& observe) {
  const long steps = std::lround(duration_s / physics_dt);
  const long ratio = std::max(1L, std::lround(control_dt / physics_dt));
  std::array<double, (M > 8 ? M : 8)> u{};  // room for optional inputs (CAVERN_MAX_INPUT)
  for (long k = 0; k < steps; ++k) {
    const double t = k * physics_dt;
    if (k % ratio == 0) {
      const auto v = v_des(t);
      m.controller(x.data(), v.data(), u.data());
    }
    rk4_step(m, x, u.data(), nullptr, physics_dt);
    if constexpr (requires { m.normalize(x.data()); }) m.normalize(x.data());
    observe((k + 1) * physics_dt, x);
  }
}

}  // namespace cavern::test

#endif  // CAVERN_TESTS_VEHICLES_SIM_UTIL_HPP
