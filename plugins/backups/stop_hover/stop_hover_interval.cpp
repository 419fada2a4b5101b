// Interval lower bound of the stop_hover backup-set function; compiled with -frounding-math.
#include <cfenv>

#include "stop_hover.hpp"

namespace cavern::plugins {
namespace {

// Upper bound of acos(c) for c in [-1, 1]: libm's acos in round-to-nearest, widened upward.
double acos_up(double c) {
  const int mode = std::fegetround();
  std::fesetround(FE_TONEAREST);
  double a = std::acos(c);
  std::fesetround(mode);
  for (int i = 0; i < 4; ++i) a = std::nextafter(a, INFINITY);
  return std::min(a, std::nextafter(std::numbers::pi, INFINITY));
}

// Lower bound of 1 - sqrt(sum of squares) / threshold.
double norm_margin_lower(const cavern_interval* v, double threshold) {
  Interval s2(0.0);
  for (int i = 0; i < 3; ++i) s2 += square(Interval(v[i].lo, v[i].hi));
  const Interval m = Interval(1.0) - sqrt(s2) / threshold;
  return m.lower();
}

}  // namespace

double StopHover::backup_set_lower(const cavern_kinematics_interval& k) const {
  const double mv = norm_margin_lower(k.velocity, p_.max_speed_mps);
  const double mw = norm_margin_lower(k.omega, max_rate_radps_);
  const Interval c =
      cos(Interval(k.rpy[0].lo, k.rpy[0].hi)) * cos(Interval(k.rpy[1].lo, k.rpy[1].hi));
  // acos decreases, so the largest tilt comes from the smallest cos(roll) cos(pitch).
  const double c_lo = std::clamp(c.lower(), -1.0, 1.0);
  const Interval mt = Interval(1.0) - Interval(acos_up(c_lo)) / max_tilt_rad_;
  return std::min({mv, mw, mt.lower()});
}

}  // namespace cavern::plugins
