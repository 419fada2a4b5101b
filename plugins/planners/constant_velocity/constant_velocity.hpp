// Planner plugin `constant_velocity`: the same velocity command at every tick.
//
// Params (all optional):
//   velocity_mps  [m/s]   array of 3 numbers, default [0, 0, 0]: commanded vx, vy, vz (world)
//   yaw_rate_dps  [deg/s] number, default 0: commanded yaw rate
//   start_s       [s]     number >= 0, default 0: hover (zero command) before this time
//   stop_s        [s]     number, default -1: hover after this time (< 0: never)
// Never reports done.
#ifndef CAVERN_PLUGINS_CONSTANT_VELOCITY_HPP
#define CAVERN_PLUGINS_CONSTANT_VELOCITY_HPP

#include <cavern/sdk.hpp>
#include <cmath>

namespace cavern::plugins {

class ConstantVelocity {
 public:
  struct Params {
    std::vector<double> velocity_mps{0, 0, 0};
    double yaw_rate_dps = 0;
    double start_s = 0;
    double stop_s = -1;
  };
  // The entries for Params or a struct derived from it (constant_velocity_mapped adds a map).
  template <class P>
  static std::vector<ParamEntry<P>> param_entries() {
    return {vector("velocity_mps", member_of<P>(&Params::velocity_mps), "m/s",
                   "commanded velocity (world)", 3, between(-50, 50)),
            number("yaw_rate_dps", member_of<P>(&Params::yaw_rate_dps), "deg/s",
                   "commanded yaw rate", between(-720, 720)),
            number("start_s", member_of<P>(&Params::start_s), "s", "hover before this time",
                   non_negative()),
            number("stop_s", member_of<P>(&Params::stop_s), "s",
                   "hover after this time (< 0: never)")};
  }
  static const ParamTable<Params>& param_table() {
    static const ParamTable<Params> t(param_entries<Params>());
    return t;
  }
  ConstantVelocity(const Params& p, const cavern_host*) : p_(p) {}

  void plan(const cavern_planner_input& in, cavern_planner_output& out) const {
    const bool active = in.t >= p_.start_s && (p_.stop_s < 0 || in.t < p_.stop_s);
    for (int i = 0; i < 3; ++i) out.v_des[i] = active ? p_.velocity_mps[static_cast<size_t>(i)] : 0;
    out.v_des[3] = active ? p_.yaw_rate_dps * M_PI / 180.0 : 0;
    out.done = 0;
  }

 private:
  Params p_;
};

}  // namespace cavern::plugins

#endif
