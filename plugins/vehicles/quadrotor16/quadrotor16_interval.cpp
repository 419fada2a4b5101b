// The interval instantiation of the quadrotor's f. Compiled with -frounding-math (see
// CMakeLists.txt): Boost's opposite-rounding policy is only correct when the compiler may not
// move floating-point operations across rounding-mode changes.
#include "quadrotor16_model.hpp"

namespace cavern::plugins {

template void Quadrotor16Model::f<IntervalRaw>(const IntervalRaw*, const double*,
                                               const IntervalRaw*, IntervalRaw*) const;

void Quadrotor16Model::dynamics_interval(const IntervalRaw* x, const double* u,
                                         const IntervalRaw* d, IntervalRaw* xdot) const {
  f<IntervalRaw>(x, u, d, xdot);
}

}  // namespace cavern::plugins
