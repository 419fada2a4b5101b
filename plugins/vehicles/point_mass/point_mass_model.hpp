// A point-mass vehicle with a first-order velocity response, for fast tests.
//
// State (6):  x, y, z (m, world ENU) | vx, vy, vz (m/s, world).
// Input (4):  commanded velocity vx, vy, vz (m/s, world) and yaw rate (rad/s, ignored).
// Dynamics:   p' = v,
//             v' = sat((v_cmd - v) / tau, a_max) + d / m,
// where sat clamps each axis to [-a_max, a_max] (per axis rather than on the norm, so that the
// interval version is a monotone clamp) and d is the external force on the centre of mass (N,
// world). The controller passes the velocity command through: u = v_des.
// Kinematics: attitude and body rates are always zero.
//
// Parameters (JSON key, unit, default). All optional.
//  mass_kg             kg     1.2   turns the disturbance force into an acceleration
//                                   (the quadrotor16 default, so force bounds compare).
//  time_constant_s     s      0.3   tau of the velocity response (about the quadrotor's
//                                   closed-loop horizontal response).
//  max_accel_mps2      m/s^2  10    per-axis saturation of the commanded acceleration.
//  collision_radius_m  m      0.25  radius of the collision sphere (DESIGN.md).
#ifndef CAVERN_PLUGINS_POINT_MASS_MODEL_HPP
#define CAVERN_PLUGINS_POINT_MASS_MODEL_HPP

#include <cavern/plugin_abi.h>

#include <algorithm>
#include <cavern/interval.hpp>
#include <cavern/params.hpp>

namespace cavern::plugins {

struct PointMassParams {
  double mass_kg = 1.2;
  double time_constant_s = 0.3;
  double max_accel_mps2 = 10.0;
  double collision_radius_m = 0.25;
};

class PointMassModel {
 public:
  static constexpr int kStateDim = 6;
  static constexpr int kInputDim = 4;
  using Params = PointMassParams;

  static const ParamTable<Params>& param_table() {
    using P = Params;
    static const ParamTable<P> t{
        number("mass_kg", &P::mass_kg, "kg", "vehicle mass m", positive()),
        number("time_constant_s", &P::time_constant_s, "s", "velocity time constant tau",
               positive()),
        number("max_accel_mps2", &P::max_accel_mps2, "m/s^2",
               "per-axis saturation of the commanded acceleration", positive()),
        number("collision_radius_m", &P::collision_radius_m, "m", "radius of the collision sphere",
               positive()),
    };
    return t;
  }

  PointMassModel() = default;
  explicit PointMassModel(const Params& p) : p_(p) {}
  const Params& params() const { return p_; }

  // x_dot = f(x, u, d) for double and cavern::IntervalRaw (instantiated in
  // point_mass_interval.cpp, compiled with -frounding-math).
  template <class S>
  void f(const S* x, const double* u, const S* d, S* xdot) const;

  void dynamics(const double* x, const double* u, const double* d, double* xdot) const {
    static constexpr double kZero[3] = {0, 0, 0};
    f<double>(x, u, d ? d : kZero, xdot);
  }
  // Requires an active cavern::RoundingGuard.
  void dynamics_interval(const IntervalRaw* x, const double* u, const IntervalRaw* d,
                         IntervalRaw* xdot) const;

  void controller(const double*, const double* v_des, double* u) const {
    for (int i = 0; i < kInputDim; ++i) u[i] = v_des[i];
  }
  void hover_state(const double* position, double, double* x) const {
    for (int i = 0; i < 3; ++i) {
      x[i] = position[i];
      x[3 + i] = 0.0;
    }
  }
  cavern_kinematics kinematics(const double* x) const {
    cavern_kinematics k{};
    for (int i = 0; i < 3; ++i) {
      k.position[i] = x[i];
      k.velocity[i] = x[3 + i];
    }
    return k;
  }
  cavern_kinematics_interval kinematics_interval(const IntervalRaw* x) const {
    cavern_kinematics_interval k{};
    for (int i = 0; i < 3; ++i) {
      k.position[i] = to_abi(x[i]);
      k.velocity[i] = to_abi(x[3 + i]);
    }
    return k;
  }
  cavern_vehicle_info info() const {
    static const char* const kStateNames[kStateDim] = {"x", "y", "z", "vx", "vy", "vz"};
    static const char* const kInputNames[kInputDim] = {"vx_cmd", "vy_cmd", "vz_cmd",
                                                       "yaw_rate_cmd"};
    cavern_vehicle_info i{};
    i.state_dim = kStateDim;
    i.input_dim = kInputDim;
    i.collision_radius_m = p_.collision_radius_m;
    i.mass_kg = p_.mass_kg;
    i.state_names = kStateNames;
    i.input_names = kInputNames;
    return i;
  }

 private:
  Params p_{};
};

template <class S>
void PointMassModel::f(const S* x, const double* u, const S* d, S* xdot) const {
  using std::max;
  using std::min;
  const double a = p_.max_accel_mps2;
  for (int i = 0; i < 3; ++i) {
    xdot[i] = x[3 + i];
    const S cmd = (S(u[i]) - x[3 + i]) / p_.time_constant_s;
    xdot[3 + i] = max(min(cmd, a), -a) + d[i] / p_.mass_kg;
  }
}

extern template void PointMassModel::f<IntervalRaw>(const IntervalRaw*, const double*,
                                                    const IntervalRaw*, IntervalRaw*) const;

}  // namespace cavern::plugins

#endif  // CAVERN_PLUGINS_POINT_MASS_MODEL_HPP
