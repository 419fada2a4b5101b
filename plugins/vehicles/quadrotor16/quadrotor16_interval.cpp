// The interval instantiation of the quadrotor's f. Compiled with -frounding-math (see
// CMakeLists.txt): Boost's opposite-rounding policy is only correct when the compiler may not
// move floating-point operations across rounding-mode changes.
#include "quadrotor16_model.hpp"

namespace cavern::plugins {

template void Quadrotor16Model::f<IntervalRaw>(const IntervalRaw*, const double*,
                                               const IntervalRaw*, IntervalRaw*) const;

// flatten: the Boost interval operations (operator* was out of line, ~7% of the robust
// backup filter's call) and f are inlined into the three entry points. Inlining keeps every
// operation and its order (Boost's opposite-rounding policy forces each result through a
// volatile, and -frounding-math keeps the compiler from folding them), so the bits are the
// same (checked when introduced: a hex dump of every box of the interval flow on the filter
// benchmark's states was identical; tests/vehicles and tests/filters check the enclosures).
// sin_cos's round-to-nearest window, inlined with f, still holds only the sincos calls.
[[gnu::flatten]] void Quadrotor16Model::dynamics_interval(const IntervalRaw* x, const double* u,
                                                          const IntervalRaw* d,
                                                          IntervalRaw* xdot) const {
  f<IntervalRaw>(x, u, d, xdot);
}

[[gnu::flatten]] IntervalRaw Quadrotor16Model::dynamics_interval_component(
    size_t i, const IntervalRaw* x, const double* u, const IntervalRaw* d) const {
  const size_t n = static_cast<size_t>(state_dim());
  // The same expressions as f<IntervalRaw> for these components.
  if (i < 3) return x[kVx + i];
  if (i >= kOmega1 && i < kOmega1 + 4) return rotor_rate(x[i], sq(x[i]), u[i - kOmega1]);
  if (has_integral() && i >= static_cast<size_t>(kInt) && i < n)
    return IntervalRaw(u[kErr + (i - kInt)]);
  IntervalRaw all[kMaxStateDim];
  f<IntervalRaw>(x, u, d, all);
  return all[i];
}

[[gnu::flatten]] bool Quadrotor16Model::scalar_component_step(size_t i, const IntervalRaw& x0,
                                                              const IntervalRaw& range,
                                                              const double* u, double h,
                                                              IntervalRaw& out) const {
  if (i < static_cast<size_t>(kOmega1) || i >= static_cast<size_t>(kOmega1 + 4)) return false;
  const double v = u[i - kOmega1];
  const IntervalRaw hh(h);
  const IntervalRaw second =
      hh * hh / 2.0 * (rotor_rate_slope(range) * rotor_rate(range, sq(range), v));
  auto end = [&](double w) {
    const IntervalRaw wi(w);
    return wi + hh * rotor_rate(wi, sq(wi), v) + second;
  };
  out = IntervalRaw(end(x0.lower()).lower(), end(x0.upper()).upper());
  return true;
}

}  // namespace cavern::plugins
