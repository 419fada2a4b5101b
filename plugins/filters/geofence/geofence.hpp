// Filter plugin `geofence`: the paper's performance filter (§II-D, Fig. 4).
//
// Let o be the nearest sensed point, n the unit vector from the vehicle towards o and
// c = |o - p| - r the clearance of the collision sphere (r = the vehicle's collision radius).
// The component of the command towards the obstacle, v_n = v . n, is limited to
//   v_n <= gain (c - soft_margin_m)                                   if c >= soft_margin_m,
//   v_n <= -max_push_mps min(1, (soft_margin_m - c) / (soft_margin_m - hard_margin_m))  else,
// by removing the excess along n (v <- v - (v_n - limit) n); the other components pass.
// Outside, the allowed approach speed shrinks linearly with the clearance, so more and more
// of the velocity towards the point is removed as the soft margin gets near (and none far
// away); inside the soft margin the limit is negative: the command is pushed back out, with
// a push speed growing linearly from 0 at the soft margin to max_push_mps at the hard
// margin. The law is continuous in c and in v. With perfect velocity tracking it keeps
// c >= soft_margin_m (the paper's remark), but the plant does not track perfectly: this is a
// performance filter, the backup filter gives the guarantee. Yaw rate passes through.
// Only the nearest point is used (as in the paper); an empty cloud passes v_in.
//
// Params (key, unit, default):
//  soft_margin_m  m     0.5   clearance the filter tries to keep
//  hard_margin_m  m     0.2   clearance at which the push-out reaches max_push_mps
//                             (must be < soft_margin_m)
//  gain           1/s   2.0   allowed approach speed per metre of clearance beyond the soft margin
//  max_push_mps   m/s   0.5   push-out speed at (and inside) the hard margin
// Diagnostics: h_T = c - hard_margin_m (the point-cloud barrier h at x_hat); lambda =
// 1 - |v_safe - v_in| / |v_in| (linear part, clipped to [0, 1]; 1 when v_in = 0 and nothing
// changed), backup_active = 0.
#ifndef CAVERN_FILTERS_GEOFENCE_HPP
#define CAVERN_FILTERS_GEOFENCE_HPP

#include <algorithm>
#include <cavern/sdk.hpp>
#include <cmath>

namespace cavern::filters {

// The intervention measure shared by the non-blending filters.
inline double intervention_lambda(const double* v_in, const double* v_safe) {
  double dn = 0, vn = 0;
  for (int i = 0; i < 3; ++i) {
    dn += (v_safe[i] - v_in[i]) * (v_safe[i] - v_in[i]);
    vn += v_in[i] * v_in[i];
  }
  dn = std::sqrt(dn);
  vn = std::sqrt(vn);
  if (vn < 1e-9) return dn < 1e-9 ? 1.0 : 0.0;
  return std::clamp(1.0 - dn / vn, 0.0, 1.0);
}

class Geofence {
 public:
  struct Params {
    double soft_margin_m = 0.5;
    double hard_margin_m = 0.2;
    double gain = 2.0;
    double max_push_mps = 0.5;
  };
  static const ParamTable<Params>& param_table() {
    using P = Params;
    static const ParamTable<P> t = [] {
      ParamTable<P> tt{
          number("soft_margin_m", &P::soft_margin_m, "m", "clearance the filter tries to keep",
                 positive()),
          number("hard_margin_m", &P::hard_margin_m, "m",
                 "clearance where the push-out reaches max_push_mps", non_negative()),
          number("gain", &P::gain, "1/s",
                 "allowed approach speed per metre of clearance beyond the soft margin",
                 positive()),
          number("max_push_mps", &P::max_push_mps, "m/s", "push-out speed at the hard margin",
                 non_negative()),
      };
      tt.with_check([](const P& p, const std::string& base) {
        if (!(p.hard_margin_m < p.soft_margin_m))
          throw ParamError(base + "/hard_margin_m: expected a number below soft_margin_m (" +
                           Json(p.soft_margin_m).dump() + "), got " + Json(p.hard_margin_m).dump());
      });
      return tt;
    }();
    return t;
  }

  Geofence(const Params& p, double collision_radius) : p_(p), r_(collision_radius) {}
  Geofence(const Params& p, const cavern_host* host)
      : p_(p), r_(host ? VehicleRef(host->vehicle).info().collision_radius_m : 0.25) {}

  // The limit on the approach speed at clearance c.
  double approach_limit(double c) const {
    if (c >= p_.soft_margin_m) return p_.gain * (c - p_.soft_margin_m);
    const double s = (p_.soft_margin_m - c) / (p_.soft_margin_m - p_.hard_margin_m);
    return -p_.max_push_mps * std::min(1.0, s);
  }

  // Core law: p position, o nearest point, v_in / v_out 4 numbers. Returns the clearance c.
  double apply(const double* p, const double* o, const double* v_in, double* v_out) const {
    for (int i = 0; i < 4; ++i) v_out[i] = v_in[i];
    double n[3], d = 0;
    for (int i = 0; i < 3; ++i) {
      n[i] = o[i] - p[i];
      d += n[i] * n[i];
    }
    d = std::sqrt(d);
    const double c = d - r_;
    if (d < 1e-12) return c;  // on the point: no direction; the backup filter handles it
    for (double& ni : n) ni /= d;
    const double vn = v_in[0] * n[0] + v_in[1] * n[1] + v_in[2] * n[2];
    const double lim = approach_limit(c);
    if (vn > lim)
      for (int i = 0; i < 3; ++i) v_out[i] -= (vn - lim) * n[i];
    return c;
  }

  void filter(const cavern_filter_input& in, cavern_filter_output& out) const {
    for (int i = 0; i < 4; ++i) out.v_safe[i] = in.v_in[i];
    out.backup_active = 0;
    out.lambda = 1.0;
    const cavern_obstacles* obs = in.obstacles;
    if (!obs || obs->count == 0 || !obs->nearest) return;
    size_t idx = 0;
    obs->nearest(obs->ctx, in.x_hat, &idx);
    if (idx >= obs->count) return;
    const double c = apply(in.x_hat, obs->points + 3 * idx, in.v_in, out.v_safe);
    out.h_T = c - p_.hard_margin_m;
    out.lambda = intervention_lambda(in.v_in, out.v_safe);
  }

  const Params& params() const { return p_; }

 private:
  Params p_;
  double r_;
};

}  // namespace cavern::filters

#endif
