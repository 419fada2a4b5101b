// Backup plugin `stop_hover`: stop and hover in place (the paper's backup policy), optionally
// backing away from the sensed cloud.
//
// v_b(x) = (0, 0, 0, 0): zero velocity and zero yaw rate, whatever the state (the default,
// retreat_distance_m = 0, and whenever no cloud is given).
//
// Retreat (retreat_distance_m = D > 0): with the sensed cloud (the ABI's velocity_near), let q
// be the nearest sensed point to the position p and d = |p - q| (from the vehicle's centre).
//   v_b = retreat_speed_mps * (1 - d / D) * (p - q) / d   while d < D,   0 otherwise,
// yaw rate 0: a stopped vehicle pushed towards something (a disturbance the stop cannot
// reject, estimate drift) is driven back out to d = D instead of holding where it is. Why:
// under stop-and-hover alone a 1 N force moves the hovering quadrotor ~0.4 m before the
// integral action catches it (gust: 0.17 m of clearance left), and in the caves a stopped
// vehicle drifting into a wall at 0.2-0.5 m/s was every contact of session 11. The
// direction comes from the single nearest point, so in a passage narrower than 2 D the
// command flips side as the vehicle crosses the middle (a small oscillation about it, not a
// drift). d is measured from the centre: set D above the collision radius plus the filter's
// hard margin (quadrotor16: 0.25 + 0.2 m) to act before the barrier is reached.
// The backup set is the same as without the retreat: speeds up to retreat_speed_mps (which
// must be below max_speed_mps) keep h_b >= 1 - retreat_speed_mps / max_speed_mps > 0 once the
// stop is over. That the retreating vehicle stays in S_b and away from the cloud after the
// horizon is argued (it moves at most retreat_speed_mps, away from the nearest point, and
// stops at D), not proved.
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
//  retreat_distance_m  m    0     centre distance to the nearest sensed point below which the
//                                policy backs away; 0 = off (the paper's stop and hover).
//  retreat_speed_mps   m/s  0.25  retreat speed at d = 0 (linear down to 0 at D); below
//                                max_speed_mps.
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
  double retreat_distance_m = 0.0;
  double retreat_speed_mps = 0.25;
};

class StopHover {
 public:
  using Params = StopHoverParams;
  static const ParamTable<Params>& param_table() {
    using P = Params;
    static const ParamTable<P> t = [] {
      ParamTable<P> tt{
          number("max_speed_mps", &P::max_speed_mps, "m/s", "speed threshold of the backup set",
                 positive()),
          number("max_rate_dps", &P::max_rate_dps, "deg/s",
                 "body-rate magnitude threshold of the backup set", positive()),
          number("max_tilt_deg", &P::max_tilt_deg, "deg", "tilt threshold of the backup set",
                 Range{0.0, 90.0, true, false}),
          number("retreat_distance_m", &P::retreat_distance_m, "m",
                 "centre distance to the nearest sensed point below which v_b backs away (0 = "
                 "off)",
                 Range{0.0, 10.0, false, false}),
          number("retreat_speed_mps", &P::retreat_speed_mps, "m/s",
                 "retreat speed at zero distance, linear down to 0 at retreat_distance_m",
                 positive()),
      };
      tt.with_check([](const P& p, const std::string& base) {
        if (!(p.retreat_speed_mps < p.max_speed_mps))
          throw ParamError(base + "/retreat_speed_mps: expected a number below max_speed_mps (" +
                           Json(p.max_speed_mps).dump() + "), got " +
                           Json(p.retreat_speed_mps).dump());
      });
      return tt;
    }();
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
  // With the sensed cloud: the retreat above (zero when it is off, or no cloud is given).
  void velocity(const cavern_kinematics& k, const cavern_obstacles* obs, double* v_b) const {
    velocity(k, v_b);
    const double D = p_.retreat_distance_m;
    if (!(D > 0) || !obs || obs->count == 0 || !obs->nearest) return;
    size_t i = 0;
    const double d = obs->nearest(obs->ctx, k.position, &i);
    if (!(d < D) || !(d > 1e-9) || i >= obs->count) return;
    const double* q = obs->points + 3 * i;
    const double s = p_.retreat_speed_mps * (1.0 - d / D) / d;
    for (int c = 0; c < 3; ++c) v_b[c] = s * (k.position[c] - q[c]);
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
