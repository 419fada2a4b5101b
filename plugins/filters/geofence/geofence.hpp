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
// Opposite wall (opposite_wall, off by default; session 32). In a passage narrower than twice
// the soft margin the nearest point changes sides at the middle, and so does the push: the
// law is discontinuous there and the vehicle chatters about the middle (in the closed-loop
// test of a hover between walls 1.4 m apart without a force: 0.08 m of swing with the
// look-ahead below, 0.016 m with opposite_wall as well). With opposite_wall, a second query
// from the mirror point p - (o - p) finds o2, the nearest point on the far side; if it lies
// across the vehicle from o (n . n2 < -0.5), both are taken as parallel walls normal to
// a = (n - n2) / |n - n2|. Each limits the speed towards it, v . a <= L(c) and
// -v . a <= L(c2) (L the limit above), and v . a is clamped into [-L(c2), L(c)]; when that
// interval is empty (both walls inside the soft margin push harder than the passage allows),
// v . a is set to its middle, (L(c) - L(c2)) / 2: zero halfway between the walls and growing
// towards the middle on either side, a spring instead of a switch. With no opposite point
// (or one far away, whose bound does not bind) this is the law above along a.
//
// Look-ahead (lookahead_s > 0, off by default; session 32). The plant lags its command, so a
// law of the position alone is underdamped: pushed out at the soft margin, the vehicle is
// still moving when the push ends, and between two walls it swings from one to the other (in
// the paper cave a vehicle held in its backup swung +/-0.3 m at up to 0.7 m/s between walls
// 1.4 m apart and came within 0.12 m of them, session 30's closest passes).
// With lookahead_s = tau the law is applied at the position tau ahead, p + tau v (v the
// estimate's velocity): moving towards a wall it sees less clearance and brakes sooner, moving
// away it sees more and stops pushing sooner (phase lead, as the D term of a PD loop). At rest
// the law is unchanged. The step tau v is shortened to half the distance from p to its nearest
// point, so the point the law sees stays inside the ball around p that holds no point (at
// speed along a gallery, p + tau v could otherwise lie beyond a wall, where "away from the
// nearest point" is into it). h_T stays the clearance at p.
//
// Params (key, unit, default):
//  soft_margin_m  m     0.5   clearance the filter tries to keep
//  hard_margin_m  m     0.2   clearance at which the push-out reaches max_push_mps
//                             (must be < soft_margin_m)
//  gain           1/s   2.0   allowed approach speed per metre of clearance beyond the soft margin
//  max_push_mps   m/s   0.5   push-out speed at (and inside) the hard margin
//  opposite_wall  -     false also limit the approach to the nearest point across the vehicle
//  lookahead_s    s     0     apply the law at p + lookahead_s v (0 = at p, the paper)
// Diagnostics: h_T = c - hard_margin_m (the point-cloud barrier h at x_hat); lambda =
// 1 - |v_safe - v_in| / |v_in| (linear part, clipped to [0, 1]; 1 when v_in = 0 and nothing
// changed), backup_active = 0.
#ifndef CAVERN_FILTERS_GEOFENCE_HPP
#define CAVERN_FILTERS_GEOFENCE_HPP

#include <algorithm>
#include <cavern/sdk.hpp>
#include <cmath>
#include <optional>
#include <utility>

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
    bool opposite_wall = false;
    double lookahead_s = 0.0;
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
          boolean("opposite_wall", &P::opposite_wall,
                  "also limit the approach to the nearest point across the vehicle (found from "
                  "the mirror point); between two walls inside the soft margin the push is "
                  "their limits' mean, not the nearer one's"),
          number("lookahead_s", &P::lookahead_s, "s",
                 "apply the law at the position this far ahead at the estimated velocity (0 = "
                 "at the position, the paper)",
                 between(0.0, 5.0)),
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

  // The vehicle gives the estimate's velocity (lookahead_s); without one the law is at p.
  Geofence(const Params& p, double collision_radius, std::optional<VehicleRef> vehicle = {})
      : p_(p), r_(collision_radius), vehicle_(std::move(vehicle)) {}
  Geofence(const Params& p, const cavern_host* host)
      : p_(p),
        r_(host ? VehicleRef(host->vehicle).info().collision_radius_m : 0.25),
        vehicle_(host ? std::optional<VehicleRef>(VehicleRef(host->vehicle)) : std::nullopt) {}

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

  // The two-wall law (see the file comment): o the nearest point, o2 the one across the
  // vehicle. Returns the clearance to o.
  double apply_two(const double* p, const double* o, const double* o2, const double* v_in,
                   double* v_out) const {
    for (int i = 0; i < 4; ++i) v_out[i] = v_in[i];
    double a[3], d = 0, d2 = 0, an = 0;
    for (int i = 0; i < 3; ++i) {
      d += (o[i] - p[i]) * (o[i] - p[i]);
      d2 += (o2[i] - p[i]) * (o2[i] - p[i]);
    }
    d = std::sqrt(d);
    d2 = std::sqrt(d2);
    const double c = d - r_;
    if (d < 1e-12 || d2 < 1e-12) return c;
    for (int i = 0; i < 3; ++i) {
      a[i] = (o[i] - p[i]) / d - (o2[i] - p[i]) / d2;
      an += a[i] * a[i];
    }
    an = std::sqrt(an);
    for (double& ai : a) ai /= an;  // |n - n2| > 1 when they oppose
    const double va = v_in[0] * a[0] + v_in[1] * a[1] + v_in[2] * a[2];
    const double hi = approach_limit(c), lo = -approach_limit(d2 - r_);
    const double want = lo <= hi ? std::clamp(va, lo, hi) : 0.5 * (lo + hi);
    for (int i = 0; i < 3; ++i) v_out[i] += (want - va) * a[i];
    return c;
  }

  // With opposite_wall: the point across the vehicle from o (nearest to the mirror point
  // 2p - o), if it is across (the directions to o and to it at more than 120 degrees).
  static bool opposite_point(const cavern_obstacles* obs, const double* p, const double* o,
                             size_t* idx) {
    const double q[3] = {2 * p[0] - o[0], 2 * p[1] - o[1], 2 * p[2] - o[2]};
    obs->nearest(obs->ctx, q, idx);
    if (*idx >= obs->count) return false;
    const double* o2 = obs->points + 3 * *idx;
    double dot = 0, n1 = 0, n2 = 0;
    for (int i = 0; i < 3; ++i) {
      dot += (o[i] - p[i]) * (o2[i] - p[i]);
      n1 += (o[i] - p[i]) * (o[i] - p[i]);
      n2 += (o2[i] - p[i]) * (o2[i] - p[i]);
    }
    return dot < -0.5 * std::sqrt(n1 * n2);
  }

  void filter(const cavern_filter_input& in, cavern_filter_output& out) const {
    for (int i = 0; i < 4; ++i) out.v_safe[i] = in.v_in[i];
    out.backup_active = 0;
    out.lambda = 1.0;
    const cavern_obstacles* obs = in.obstacles;
    if (!obs || obs->count == 0 || !obs->nearest) return;
    size_t idx = 0, idx2 = 0;
    const double* x = in.x_hat;
    double ahead[3];
    double c_here = NAN;
    bool found = false;  // idx already holds the nearest point to x
    if (p_.lookahead_s > 0 && vehicle_) {
      const double d0 = obs->nearest(obs->ctx, in.x_hat, &idx);
      c_here = d0 - r_;
      const cavern_kinematics k = vehicle_->kinematics(in.x_hat);
      double step[3], len = 0;
      for (int i = 0; i < 3; ++i) {
        step[i] = p_.lookahead_s * k.velocity[i];
        len += step[i] * step[i];
      }
      len = std::sqrt(len);
      const double scale = len > 0.5 * d0 ? 0.5 * d0 / len : 1.0;
      for (int i = 0; i < 3; ++i) ahead[i] = in.x_hat[i] + scale * step[i];
      x = ahead;
      found = len == 0;  // at rest the point ahead is p
    }
    if (!found) obs->nearest(obs->ctx, x, &idx);
    if (idx >= obs->count) return;
    const double* o = obs->points + 3 * idx;
    const double c = p_.opposite_wall && opposite_point(obs, x, o, &idx2)
                         ? apply_two(x, o, obs->points + 3 * idx2, in.v_in, out.v_safe)
                         : apply(x, o, in.v_in, out.v_safe);
    out.h_T = (std::isnan(c_here) ? c : c_here) - p_.hard_margin_m;
    out.lambda = intervention_lambda(in.v_in, out.v_safe);
  }

  const Params& params() const { return p_; }

 private:
  Params p_;
  double r_;
  std::optional<VehicleRef> vehicle_;
};

}  // namespace cavern::filters

#endif
