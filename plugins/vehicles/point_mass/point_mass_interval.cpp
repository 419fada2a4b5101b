// The interval instantiation of the point mass's f, compiled with -frounding-math.
#include "point_mass_model.hpp"

namespace cavern::plugins {

template void PointMassModel::f<IntervalRaw>(const IntervalRaw*, const double*, const IntervalRaw*,
                                             IntervalRaw*) const;

void PointMassModel::dynamics_interval(const IntervalRaw* x, const double* u, const IntervalRaw* d,
                                       IntervalRaw* xdot) const {
  f<IntervalRaw>(x, u, d, xdot);
}

}  // namespace cavern::plugins
