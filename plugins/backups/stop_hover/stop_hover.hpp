// Backup plugin `stop_hover`: stop and hover in place.
//
// v_b(x) = (0, 0, 0, 0): zero velocity and zero yaw rate, whatever the state.
//
// Backup set S_b = {speed, body-rate magnitude and tilt all at most their thresholds}, with
//   h_b(x) = min(1 - |v| / max_speed, 1 - |w| / max_rate, 1 - tilt / max_tilt),
//   tilt   = acos(cos(roll) cos(pitch))  (angle between body z and world z).
// h_b is dimensionless: 1 at rest and level, 0 on the boundary of S_b, negative outside; each
// term is a margin normalised by its threshold so that no unit dominates. h_b >= 0 exactly
// when all three quantities are within their thresholds.
//
// backup_set_lower(box) is a sound lower bound of h_b over a cavern_kinematics_interval: it
// uses cavern::Interval (which manages the rounding mode itself, so it is also correct under
// the host's active RoundingGuard) and an acos widened outward by 4 ulps, computed in
// round-to-nearest.
//
// Parameters (JSON key, unit, default). All optional.
//  max_speed_mps  m/s    0.5   speed threshold |v|.
//  max_rate_dps   deg/s  60    body-rate threshold |w|.
//  max_tilt_deg   deg    15    tilt threshold, in (0, 90].
#ifndef CAVERN_PLUGINS_STOP_HOVER_HPP
#define CAVERN_PLUGINS_STOP_HOVER_HPP

#include <algorithm>
#include <cavern/sdk.hpp>
#include <cmath>
#include <numbers>

namespace cavern::plugins {

struct StopHoverParams {
  double max_speed_mps = 0.5;
  double max_rate_dps = 60.0;
  double max_tilt_deg = 15.0;
};

class StopHover {
 public:
  using Params = StopHoverParams;
  static const ParamTable<Params>& param_table() {
    using P = Params;
    static const ParamTable<P> t{
        number("max_speed_mps", &P::max_speed_mps, "m/s", "speed threshold of the backup set",
               positive()),
        number("max_rate_dps", &P::max_rate_dps, "deg/s",
               "body-rate magnitude threshold of the backup set", positive()),
        number("max_tilt_deg", &P::max_tilt_deg, "deg", "tilt threshold of the backup set",
               Range{0.0, 90.0, true, false}),
    };
    return t;
  }

  explicit StopHover(const Params& p = {}, const cavern_host* = nullptr)
      : p_(p),
        max_rate_radps_(p.max_rate_dps * std::numbers::pi / 180.0),
        max_tilt_rad_(p.max_tilt_deg * std::numbers::pi / 180.0) {}

  const Params& params() const { return p_; }
  // Thresholds in SI units as h_b uses them (rounded once, here).
  double max_rate_radps() const { return max_rate_radps_; }
  double max_tilt_rad() const { return max_tilt_rad_; }

  void velocity(const cavern_kinematics&, double* v_b) const {
    for (int i = 0; i < 4; ++i) v_b[i] = 0.0;
  }

  double backup_set(const cavern_kinematics& k) const {
    const double speed = std::hypot(k.velocity[0], k.velocity[1], k.velocity[2]);
    const double rate = std::hypot(k.omega[0], k.omega[1], k.omega[2]);
    const double c = std::clamp(std::cos(k.rpy[0]) * std::cos(k.rpy[1]), -1.0, 1.0);
    const double tilt = std::acos(c);
    return std::min(
        {1.0 - speed / p_.max_speed_mps, 1.0 - rate / max_rate_radps_, 1.0 - tilt / max_tilt_rad_});
  }

  // Sound lower bound of backup_set over the box (stop_hover_interval.cpp).
  double backup_set_lower(const cavern_kinematics_interval& k) const;

 private:
  Params p_;
  double max_rate_radps_;
  double max_tilt_rad_;
};

}  // namespace cavern::plugins

#endif  // CAVERN_PLUGINS_STOP_HOVER_HPP
