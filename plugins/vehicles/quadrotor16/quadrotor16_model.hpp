// The paper's 16-state quadrotor (Singletary et al., ICRA 2020, Section IV-A/B) as a plain class.
//
// State (16):  x, y, z (m, world ENU) | vx, vy, vz (m/s, world) | roll, pitch, yaw (rad,
//              R = Rz(yaw) Ry(pitch) Rx(roll), body to world) | wx, wy, wz (rad/s, body) |
//              Omega1..Omega4 (rotor speeds, rad/s).
// Input (4):   motor voltages V1..V4 (V).
// Optional integral action (gain_v_i > 0 or gain_vz_i > 0; off by default, as in the paper):
//              three more states ix, iy, iz (m, world) = the integral of the velocity error
//              v_des - v that the controller integrates, and three more inputs ex, ey, ez
//              (m/s), the error held over the control period, so that i' = e is part of f and
//              the prediction models of the filters integrate it like any other state.
// Disturbance: d, an external force on the centre of mass (N, world), added to (13a).
//
// Dynamics, Eq. (13)-(16):
//   M r'' = [0, 0, -M g] + Fz R(xi) e3 + d                               (13a) + disturbance
//   xi'   = T(xi) w                                                      (13b), (14)
//   J w'  = tau - w x (J w),  J = diag(Jxx, Jyy, Jzz)                    (13c)
//   Fz    = kf sum Omega_i^2                                             (15a)
//   tau   = [l kf (-O1 - O2 + O3 + O4), l kf (-O1 + O2 + O3 - O4), kt (-O1 + O2 - O3 + O4)]
//           with Oi = Omega_i^2 and l = D / (2 sqrt 2)                  (15b)
//   (J_rot + J_prop) Omega_i' = (V_i - Omega_i / Kv) / (Kv R) - kt Omega_i^2   (16)
// The rotor drag term is kt Omega^2 as in the paper (not kt Omega |Omega|): with V >= 0 the
// rotor speeds never become negative, so the two agree on every reachable state.
//
// Motor ordering (decision). The paper's (15b) is self-consistent and is taken as the
// definition: it places the motors of an X frame (body x forward, y left, z up) at
//   1 = front-right (+l, -l), 2 = rear-right (-l, -l), 3 = rear-left (-l, +l),
//   4 = front-left (+l, +l),
// with rotors 1 and 3 spinning counter-clockwise seen from above (reaction torque -z) and 2
// and 4 clockwise (+z). The paper's mixer (17) has the roll column all "-u_phi" (a typo) and
// yaw/roll signs that do not match (15b); here the mixer is the sign pattern of (15b), so a
// positive u_phi, u_theta, u_psi produces a positive tau_x, tau_y, tau_z respectively:
//   V_i = u_z + sx_i u_phi + sy_i u_theta + sz_i u_psi,
//   sx = (-1, -1, +1, +1), sy = (-1, +1, +1, -1), sz = (-1, +1, -1, +1).
//
// Velocity controller, Eq. (17)-(21), with these sign decisions:
//  - the horizontal velocity error e = v_des - v (world) is rotated into the yaw frame:
//    e_f = cos(yaw) e_x + sin(yaw) e_y (forward), e_l = -sin(yaw) e_x + cos(yaw) e_y (left);
//  - a positive pitch tilts the thrust towards +x_body, so theta_des = K_v e_f (as (20));
//    a positive roll tilts the thrust towards -y_body, so phi_des = -K_v e_l (the paper's
//    (19) has the opposite sign, which would be unstable with R = Rz Ry Rx); both are
//    saturated at +-max_tilt_deg;
//  - u_phi = K_phi (phi_des - phi) - k_phi wx, u_theta = K_theta (theta_des - theta) - k_theta wy;
//  - u_psi = k_psi (r_des - wz): positive when the yaw rate is below the command, so that it
//    produces a positive tau_z ((21) has a minus sign, again tied to its mixer); the command is
//    compared with the body rate wz as in (21) (wz = yaw rate at zero tilt);
//  - u_z = K_vz (vz_des - vz) + u_hover(phi, theta) (18), where u_hover is the voltage whose
//    steady-state rotor speed balances gravity over cos(phi) cos(theta): from (15a),
//    4 kf Omega_h^2 cos(phi) cos(theta) = M g; from (16) at steady state,
//    V_h = Omega_h / Kv + Kv R kt Omega_h^2. cos(phi) cos(theta) is floored at 0.5 (60 deg);
//  - every V_i is saturated to [v_min_v, v_max_v];
//  - integral action (optional): theta_des += K_vi i_fwd, phi_des -= K_vi i_left (the integral
//    rotated into the yaw frame like the error, before the tilt saturation) and
//    u_z += K_vzi i_z. Why: with the PD loop alone, a constant force F leaves a steady velocity
//    error of F / (M g K_v) (0.43 m/s for 1 N with the defaults), so "stop and hover" is not a
//    hover under a disturbance and the vehicle drifts into whatever is near; the integral
//    removes it (PX4's velocity loop is a PID for the same reason). Anti-windup: conditional
//    integration, e_a is fed as 0 while |i_a| >= integral_limit_m and e_a pushes it further,
//    or while |e_a| >= integral_band_mps (large transients are the P term's job). The cost:
//    with K_vi = 0.3, K_vzi = 1.5 (the disturbed scenarios) a 2 m/s step settles in 1.9 s
//    instead of 0.93 s, 6% overshoot; 1 N force steps move the hover by < 0.4 m instead of
//    drifting away (tests/vehicles/quadrotor16_test.cpp).
//
// Parameters (JSON key, unit, default, source). All optional. The defaults describe a
// generic F450-class quadrotor (2212 920 rpm/V motors, 10x4.5 in propellers, 3S battery);
// they are engineering estimates from typical datasheet values, not a system-identified
// vehicle.
//  mass_kg             kg           1.2      F450-class 0.5 m frame with 3S battery.
//  gravity_mps2        m/s^2        9.80665  standard gravity.
//  jxx_kgm2, jyy_kgm2  kg m^2       0.011    four 70 g motor+prop+ESC point masses at
//  jzz_kgm2            kg m^2       0.021    (+-0.177, +-0.177) m plus a 0.92 kg 15x15x8 cm
//                                            body box: Jxx = 0.0088 + 0.0022, Jzz = 0.0175 +
//                                            0.0035.
//  frame_diameter_m    m            0.5      D, motor-to-motor diagonal; l = D / (2 sqrt 2).
//  kf                  N s^2/rad^2  1.42e-5  thrust coefficient of a 10x4.5 in propeller
//                                            (D_p = 0.254 m) with a typical static
//                                            C_T ~ 0.11: kf = C_T rho D_p^4 / (4 pi^2),
//                                            rho = 1.225 kg/m^3; hover at 455 rad/s.
//  kt                  N m s^2/rad^2 2.3e-7  drag-torque coefficient from a typical static
//                                            C_P ~ 0.045: kt = C_P rho D_p^5 / (8 pi^3).
//  kv_radps_per_v      rad/(s V)    96.3     Kv of a 2212 920 rpm/V outrunner (920 * 2 pi / 60).
//  resistance_ohm      Ohm          0.1      winding resistance of a 2212-class motor.
//  rotor_inertia_kgm2  kg m^2       7.5e-5   J_rot + J_prop: 12 g 10 in blade (m L^2 / 12 =
//                                            6.5e-5) plus the motor bell (~1e-5). Gives a
//                                            ~58 ms motor time constant at hover.
//  v_min_v, v_max_v    V            0, 11.1  voltage saturation (no reverse; 3S nominal).
//                                            Hover needs ~5.2 V; full voltage gives a
//                                            thrust-to-weight ratio of ~3.9.
//  collision_radius_m  m            0.25     radius of the collision sphere (DESIGN.md).
//  gain_vz             V s/m        1.0      K_vz, Eq. (18).
//  gain_v              rad s/m      0.2      K_v, Eq. (19)-(20).
//  gain_phi_p          V/rad        0.8      K_phi, Eq. (19).
//  gain_phi_d          V s/rad      0.16     k_phi, Eq. (19).
//  gain_theta_p        V/rad        0.8      K_theta, Eq. (20).
//  gain_theta_d        V s/rad      0.16     k_theta, Eq. (20).
//  gain_psi_d          V s/rad      1.2      k_psi, Eq. (21).
//  max_tilt_deg        deg          30       saturation of the roll/pitch set-points.
//  gain_v_i            rad/m        0        K_vi, horizontal velocity-error integral to tilt
//                                            (0 = off; the disturbed scenarios use 0.3).
//  gain_vz_i           V/m          0        K_vzi, vertical velocity-error integral (0 = off;
//                                            1.5 in the disturbed scenarios).
//  integral_limit_m    m            0.3      anti-windup bound on |i_a|. Small on purpose: under
//                                            v_des = 0 the integral acts as a pull back to
//                                            where it started, so a large bound lets the
//                                            tracking lag wound up in flight fly the vehicle
//                                            backwards after it stops (seen in the small
//                                            cave: 0.9 m/s into the wall behind with a 1.5 m
//                                            bound). 0.3 m x K_vi 0.3 = 0.09 rad of tilt,
//                                            ~1.06 N of force at 1.2 kg.
//  integral_band_mps   m/s          0.5      e_a is integrated only while |e_a| < this, so a
//                                            velocity step does not wind the integral up.
//  integral_unwind     bool         false    outside the band, still integrate an e_a of the
//                                            opposite sign to i_a (the integral discharges
//                                            at the error's rate). Without it the band also
//                                            freezes the discharge: an integral wound up
//                                            towards a wall on the approach keeps tilting the
//                                            vehicle towards it while the P term brakes (seen
//                                            in the paper cave, session 13: i_y = -0.27 m,
//                                            i.e. 0.08 rad towards the wall, held for 3 s
//                                            while e_y = 0.8 m/s; the vehicle crept into the
//                                            wall at 0.3-0.45 m/s under the 1 N force).
// Gains: placed on the model linearised at hover (motor pole 17 rad/s; attitude loop
// s^3 + p s^2 + p B k_d s + p B K_p with B = 67 rad/s^2/V; vertical and yaw loops near
// 4 rad/s crossover), then refined on the nonlinear closed loop with the motors, RK4 at 1 ms
// and the controller at 100 Hz: from hover, a 2 m/s step settles (error within 5% for good)
// in 0.93-0.95 s horizontally with < 1% overshoot, 0.66-0.77 s vertically, and a 1 rad/s
// yaw-rate step in 0.62-0.63 s (any initial yaw, controller at 100 Hz or 1 kHz); a 5 m/s step with
// the tilt saturated settles in 1.2 s with a 0.5 m/s transient altitude rate. The documented bounds
// are the kSettling* constants below.
#ifndef CAVERN_PLUGINS_QUADROTOR16_MODEL_HPP
#define CAVERN_PLUGINS_QUADROTOR16_MODEL_HPP

#include <cavern/plugin_abi.h>

#include <algorithm>
#include <array>
#include <cavern/interval.hpp>
#include <cavern/params.hpp>
#include <cmath>
#include <cstring>
#include <numbers>
#include <type_traits>

namespace cavern::plugins {

// Parameters of Quadrotor16Model; see the table at the top of this file.
struct Quadrotor16Params {
  double mass_kg = 1.2;
  double gravity_mps2 = 9.80665;
  double jxx_kgm2 = 0.011;
  double jyy_kgm2 = 0.011;
  double jzz_kgm2 = 0.021;
  double frame_diameter_m = 0.5;
  double kf = 1.42e-5;
  double kt = 2.3e-7;
  double kv_radps_per_v = 96.3;
  double resistance_ohm = 0.1;
  double rotor_inertia_kgm2 = 7.5e-5;
  double v_min_v = 0.0;
  double v_max_v = 11.1;
  double collision_radius_m = 0.25;
  double gain_vz = 1.0;
  double gain_v = 0.2;
  double gain_phi_p = 0.8;
  double gain_phi_d = 0.16;
  double gain_theta_p = 0.8;
  double gain_theta_d = 0.16;
  double gain_psi_d = 1.2;
  double max_tilt_deg = 30.0;
  double gain_v_i = 0.0;
  double gain_vz_i = 0.0;
  double integral_limit_m = 0.3;
  double integral_band_mps = 0.5;
  bool integral_unwind = false;
};

class Quadrotor16Model {
 public:
  static constexpr int kStateDim = 16;  // without integral action
  static constexpr int kInputDim = 4;
  static constexpr int kMaxStateDim = 19;  // with integral action
  static constexpr int kMaxInputDim = 7;
  // State indices; kInt and kErr only exist with integral action.
  enum : int {
    kX = 0,
    kVx = 3,
    kRoll = 6,
    kPitch = 7,
    kYaw = 8,
    kWx = 9,
    kOmega1 = 12,
    kInt = 16,
    kErr = 4
  };

  // Settling times (s) that the default gains meet for 2 m/s velocity steps and a 1 rad/s
  // yaw-rate step from hover: time after which the tracking error stays within 5% of the
  // step (checked by tests/vehicles/quadrotor16_test.cpp).
  static constexpr double kSettlingHorizontalS = 1.5;
  static constexpr double kSettlingVerticalS = 1.0;
  static constexpr double kSettlingYawRateS = 1.0;

  // Mixer signs of (15b): column i of the roll, pitch and yaw rows.
  static constexpr std::array<double, 4> kRollSign{-1, -1, +1, +1};
  static constexpr std::array<double, 4> kPitchSign{-1, +1, +1, -1};
  static constexpr std::array<double, 4> kYawSign{-1, +1, -1, +1};

  using Params = Quadrotor16Params;

  static const ParamTable<Params>& param_table() {
    static const ParamTable<Params> table = [] {
      using P = Params;
      ParamTable<P> t{
          number("mass_kg", &P::mass_kg, "kg", "vehicle mass M", positive()),
          number("gravity_mps2", &P::gravity_mps2, "m/s^2", "gravitational acceleration g",
                 non_negative()),
          number("jxx_kgm2", &P::jxx_kgm2, "kg m^2", "body inertia about x", positive()),
          number("jyy_kgm2", &P::jyy_kgm2, "kg m^2", "body inertia about y", positive()),
          number("jzz_kgm2", &P::jzz_kgm2, "kg m^2", "body inertia about z", positive()),
          number("frame_diameter_m", &P::frame_diameter_m, "m",
                 "motor-to-motor diagonal D; arm l = D / (2 sqrt 2)", positive()),
          number("kf", &P::kf, "N s^2/rad^2", "rotor thrust coefficient", positive()),
          number("kt", &P::kt, "N m s^2/rad^2", "rotor drag-torque coefficient", positive()),
          number("kv_radps_per_v", &P::kv_radps_per_v, "rad/(s V)", "motor speed constant Kv",
                 positive()),
          number("resistance_ohm", &P::resistance_ohm, "Ohm", "motor winding resistance R",
                 positive()),
          number("rotor_inertia_kgm2", &P::rotor_inertia_kgm2, "kg m^2",
                 "J_rot + J_prop, rotor plus propeller inertia", positive()),
          number("v_min_v", &P::v_min_v, "V", "lower voltage saturation", non_negative()),
          number("v_max_v", &P::v_max_v, "V", "upper voltage saturation", positive()),
          number("collision_radius_m", &P::collision_radius_m, "m",
                 "radius of the collision sphere", positive()),
          number("gain_vz", &P::gain_vz, "V s/m", "K_vz, vertical velocity gain (18)",
                 non_negative()),
          number("gain_v", &P::gain_v, "rad s/m", "K_v, horizontal velocity to tilt (19)-(20)",
                 non_negative()),
          number("gain_phi_p", &P::gain_phi_p, "V/rad", "K_phi, roll proportional gain (19)",
                 non_negative()),
          number("gain_phi_d", &P::gain_phi_d, "V s/rad", "k_phi, roll rate gain (19)",
                 non_negative()),
          number("gain_theta_p", &P::gain_theta_p, "V/rad", "K_theta, pitch proportional gain (20)",
                 non_negative()),
          number("gain_theta_d", &P::gain_theta_d, "V s/rad", "k_theta, pitch rate gain (20)",
                 non_negative()),
          number("gain_psi_d", &P::gain_psi_d, "V s/rad", "k_psi, yaw rate gain (21)",
                 non_negative()),
          number("max_tilt_deg", &P::max_tilt_deg, "deg",
                 "saturation of the roll and pitch set-points", Range{0.0, 80.0, true, false}),
          number("gain_v_i", &P::gain_v_i, "rad/m",
                 "K_vi, horizontal velocity-error integral gain (0 = no integral action)",
                 non_negative()),
          number("gain_vz_i", &P::gain_vz_i, "V/m",
                 "K_vzi, vertical velocity-error integral gain (0 = no integral action)",
                 non_negative()),
          number("integral_limit_m", &P::integral_limit_m, "m",
                 "anti-windup bound on each velocity-error integral", positive()),
          number("integral_band_mps", &P::integral_band_mps, "m/s",
                 "an error component is integrated only while its magnitude is below this",
                 positive()),
          boolean("integral_unwind", &P::integral_unwind,
                  "outside the band, an error that drives the integral towards zero still "
                  "discharges it"),
      };
      t.with_check([](const P& p, const std::string& base) {
        if (!(p.v_max_v > p.v_min_v))
          throw ParamError(base + "/v_max_v: expected a number greater than v_min_v (" +
                           Json(p.v_min_v).dump() + "), got " + Json(p.v_max_v).dump());
        Quadrotor16Model m(p);
        if (!(m.hover_voltage(0.0, 0.0) < p.v_max_v))
          throw ParamError(base + "/v_max_v: the vehicle cannot hover: it needs " +
                           Json(m.hover_voltage(0.0, 0.0)).dump() + " V, got " +
                           Json(p.v_max_v).dump());
      });
      return t;
    }();
    return table;
  }

  Quadrotor16Model() = default;
  explicit Quadrotor16Model(const Params& p) : p_(p) {}
  const Params& params() const { return p_; }
  bool has_integral() const { return p_.gain_v_i > 0 || p_.gain_vz_i > 0; }
  int state_dim() const { return has_integral() ? kMaxStateDim : kStateDim; }
  int input_dim() const { return has_integral() ? kMaxInputDim : kInputDim; }

  // x_dot = f(x, u, d), written once for double and for cavern::IntervalRaw.
  // The interval instantiation lives in quadrotor16_interval.cpp (compiled with
  // -frounding-math); call dynamics_interval() under an active cavern::RoundingGuard.
  template <class S>
  void f(const S* x, const double* u, const S* d, S* xdot) const;

  // Double-precision f; d may be null (no disturbance).
  void dynamics(const double* x, const double* u, const double* d, double* xdot) const {
    static constexpr double kZero[3] = {0, 0, 0};
    f<double>(x, u, d ? d : kZero, xdot);
  }
  // Interval f over a box; requires an active cavern::RoundingGuard.
  void dynamics_interval(const IntervalRaw* x, const double* u, const IntervalRaw* d,
                         IntervalRaw* xdot) const;
  // Component i of dynamics_interval over the same box, bit-identical to it. Computed alone
  // (same operations as in f) for the components that do not need the rest of f: positions,
  // rotor speeds (16), which the interval flow's face bounds evaluate, and the integral
  // states; the others evaluate the whole f. Requires an active cavern::RoundingGuard.
  IntervalRaw dynamics_interval_component(size_t i, const IntervalRaw* x, const double* u,
                                          const IntervalRaw* d) const;
  // The SDK's optional scalar_component_step, for the rotor speeds: under a held voltage,
  // (16) is a scalar autonomous ODE Omega' = g(Omega), whose solutions keep their order, so
  // over x0 = [a, b] the speed after h lies in [phi_h(a), phi_h(b)]. Each end point's
  // solution is bounded by Taylor's theorem with the Lagrange remainder,
  //   phi_h(w) in w + h g(w) + (h^2 / 2) g'(range) g(range),   (Omega'' = g'(Omega) g(Omega))
  // with g'(w) = -(1 / (Kv^2 R) + 2 kt w) / J_rot and `range` the caller's enclosure of the
  // speeds over the step; all in interval arithmetic (requires a cavern::RoundingGuard).
  // Its error is second order in the step where the generic first-order step's is
  // h^2 |g'| |g| (large in a transient). False for every other component.
  bool scalar_component_step(size_t i, const IntervalRaw& x0, const IntervalRaw& range,
                             const double* u, double h, IntervalRaw& out) const;

  // Rotor speed whose steady-state thrust, summed over four rotors, balances gravity over
  // c = cos(phi) cos(theta).
  double hover_speed(double roll, double pitch) const {
    const double c = std::max(std::cos(roll) * std::cos(pitch), 0.5);
    return std::sqrt(p_.mass_kg * p_.gravity_mps2 / (4.0 * p_.kf * c));
  }
  // Steady state of (16): V = Omega / Kv + Kv R kt Omega^2.
  double steady_voltage(double omega) const {
    return omega / p_.kv_radps_per_v +
           p_.kv_radps_per_v * p_.resistance_ohm * p_.kt * omega * omega;
  }
  double hover_voltage(double roll, double pitch) const {
    return steady_voltage(hover_speed(roll, pitch));
  }

  // Cascade PD velocity controller, Eq. (17)-(21) with the sign decisions documented above,
  // plus the optional integral action.
  void controller(const double* x, const double* v_des, double* u) const {
    const double roll = x[kRoll], pitch = x[kPitch], yaw = x[kYaw];
    const double ex = v_des[0] - x[kVx], ey = v_des[1] - x[kVx + 1], ez = v_des[2] - x[kVx + 2];
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    const bool integral = has_integral();
    const double ix = integral ? x[kInt] : 0.0, iy = integral ? x[kInt + 1] : 0.0,
                 iz = integral ? x[kInt + 2] : 0.0;
    const double e_fwd = cy * ex + sy * ey, i_fwd = cy * ix + sy * iy;
    const double e_left = -sy * ex + cy * ey, i_left = -sy * ix + cy * iy;
    const double tilt = p_.max_tilt_deg * std::numbers::pi / 180.0;
    const double pitch_des = std::clamp(p_.gain_v * e_fwd + p_.gain_v_i * i_fwd, -tilt, tilt);
    const double roll_des = std::clamp(-p_.gain_v * e_left - p_.gain_v_i * i_left, -tilt, tilt);
    const double u_phi = p_.gain_phi_p * (roll_des - roll) - p_.gain_phi_d * x[kWx];
    const double u_theta = p_.gain_theta_p * (pitch_des - pitch) - p_.gain_theta_d * x[kWx + 1];
    const double u_psi = p_.gain_psi_d * (v_des[3] - x[kWx + 2]);
    const double u_z = p_.gain_vz * ez + p_.gain_vz_i * iz + hover_voltage(roll, pitch);
    for (int i = 0; i < 4; ++i) {
      const double v = u_z + kRollSign[i] * u_phi + kPitchSign[i] * u_theta + kYawSign[i] * u_psi;
      u[i] = std::clamp(v, p_.v_min_v, p_.v_max_v);
    }
    if (!integral) return;
    const double e[3] = {ex, ey, ez}, in[3] = {ix, iy, iz};
    for (int a = 0; a < 3; ++a) {
      const bool wind_up = std::fabs(in[a]) >= p_.integral_limit_m && e[a] * in[a] > 0;
      const bool in_band = std::fabs(e[a]) <= p_.integral_band_mps;
      const bool unwinding = p_.integral_unwind && e[a] * in[a] < 0;
      u[kErr + a] = !wind_up && (in_band || unwinding) ? e[a] : 0.0;
    }
  }

  // Level hover at a position and yaw: zero velocity, tilt and rates; rotors at hover speed.
  void hover_state(const double* position, double yaw, double* x) const {
    for (int i = 0; i < state_dim(); ++i) x[i] = 0.0;
    for (int i = 0; i < 3; ++i) x[kX + i] = position[i];
    x[kYaw] = wrap_angle(yaw);
    const double w = hover_speed(0.0, 0.0);
    for (int i = 0; i < 4; ++i) x[kOmega1 + i] = w;
  }

  template <class S>
  static void kinematics_of(const S* x, S* pos, S* vel, S* rpy, S* omega) {
    for (int i = 0; i < 3; ++i) {
      pos[i] = x[kX + i];
      vel[i] = x[kVx + i];
      rpy[i] = x[kRoll + i];
      omega[i] = x[kWx + i];
    }
  }
  cavern_kinematics kinematics(const double* x) const {
    cavern_kinematics k{};
    kinematics_of(x, k.position, k.velocity, k.rpy, k.omega);
    return k;
  }
  cavern_kinematics_interval kinematics_interval(const IntervalRaw* x) const {
    cavern_kinematics_interval k{};
    for (int i = 0; i < 3; ++i) {
      k.position[i] = to_abi(x[kX + i]);
      k.velocity[i] = to_abi(x[kVx + i]);
      k.rpy[i] = to_abi(x[kRoll + i]);
      k.omega[i] = to_abi(x[kWx + i]);
    }
    return k;
  }

  // Wraps yaw into (-pi, pi].
  void normalize(double* x) const { x[kYaw] = wrap_angle(x[kYaw]); }
  static double wrap_angle(double a) {
    if (a > -std::numbers::pi && a <= std::numbers::pi) return a;
    double w = std::remainder(a, 2.0 * std::numbers::pi);
    if (w <= -std::numbers::pi) w += 2.0 * std::numbers::pi;
    return w;
  }

  // Body-to-world rotation R = Rz(yaw) Ry(pitch) Rx(roll), row-major.
  static std::array<double, 9> rotation(double roll, double pitch, double yaw) {
    const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch),
                 sp = std::sin(pitch), cy = std::cos(yaw), sy = std::sin(yaw);
    return {cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr};
  }

  cavern_vehicle_info info() const {
    static const char* const kStateNames[kMaxStateDim] = {
        "x",  "y",  "z",      "vx",     "vy",     "vz",     "roll", "pitch", "yaw", "wx",
        "wy", "wz", "omega1", "omega2", "omega3", "omega4", "ix",   "iy",    "iz"};
    static const char* const kInputNames[kMaxInputDim] = {"v1", "v2", "v3", "v4", "ex", "ey", "ez"};
    cavern_vehicle_info i{};
    i.state_dim = static_cast<uint32_t>(state_dim());
    i.input_dim = static_cast<uint32_t>(input_dim());
    i.collision_radius_m = p_.collision_radius_m;
    i.mass_kg = p_.mass_kg;
    i.state_names = kStateNames;
    i.input_names = kInputNames;
    return i;
  }

 private:
  // (16) for one rotor: Omega_i' from its speed, its square and its voltage. Shared by f and
  // dynamics_interval_component so that both give the same bits.
  template <class S>
  S rotor_rate(const S& omega, const S& omega_sq, double voltage) const {
    // Dividing by Kv and R one at a time so that no rounded product enters the interval.
    const S current = (S(voltage) - omega / p_.kv_radps_per_v) / p_.resistance_ohm;
    return (current / p_.kv_radps_per_v - S(p_.kt) * omega_sq) / p_.rotor_inertia_kgm2;
  }
  // d rotor_rate / d omega (the voltage is held).
  template <class S>
  S rotor_rate_slope(const S& omega) const {
    const S back_emf = S(1.0) / p_.kv_radps_per_v / p_.resistance_ohm / p_.kv_radps_per_v;
    return (-back_emf - S(2.0 * p_.kt) * omega) / p_.rotor_inertia_kgm2;
  }

  // sqrt(2): for intervals cavern::sqrt2_interval() (the bounds of Boost's interval sqrt,
  // without its two rounding-mode switches per evaluation of f).
  template <class S>
  static S sqrt2() {
    if constexpr (std::is_same_v<S, IntervalRaw>)
      return sqrt2_interval();
    else
      return std::sqrt(S(2.0));
  }

  Params p_{};
};

template <class S>
void Quadrotor16Model::f(const S* x, const double* u, const S* d, S* xdot) const {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Params& p = p_;
  S sr, cr, sp, cp, sy, cy;
  if constexpr (std::is_same_v<S, IntervalRaw>) {
    // Callers evaluate f on boxes that often differ only in the rotor speeds (the interval
    // flow's face bounds when they go through the whole f, i.e. without
    // dynamics_interval_component), and the six interval sin/cos are most of an evaluation's
    // cost (glibc's cos also switches the rounding mode back and forth); reuse them when the
    // three angle intervals are bit-identical to the previous evaluation on this thread.
    struct TrigCache {
      double key[6] = {NAN, NAN, NAN, NAN, NAN, NAN};
      S s[3], c[3];  // sin and cos of roll, pitch, yaw
    };
    thread_local TrigCache c;
    const double key[6] = {x[kRoll].lower(),  x[kRoll].upper(), x[kPitch].lower(),
                           x[kPitch].upper(), x[kYaw].lower(),  x[kYaw].upper()};
    // On a miss, the three sines and cosines in one call (cavern::sin_cos: libm on the exact
    // endpoints, one rounding-mode switch for all six).
    if (std::memcmp(key, c.key, sizeof key) != 0) {
      static_assert(kPitch == kRoll + 1 && kYaw == kRoll + 2);
      cavern::sin_cos(&x[kRoll], 3, c.s, c.c);
      std::memcpy(c.key, key, sizeof key);
    }
    sr = c.s[0], cr = c.c[0], sp = c.s[1], cp = c.c[1], sy = c.s[2], cy = c.c[2];
  } else {
    sr = sin(x[kRoll]), cr = cos(x[kRoll]);
    sp = sin(x[kPitch]), cp = cos(x[kPitch]);
    sy = sin(x[kYaw]), cy = cos(x[kYaw]);
  }
  const S o1 = sq(x[kOmega1]), o2 = sq(x[kOmega1 + 1]), o3 = sq(x[kOmega1 + 2]),
          o4 = sq(x[kOmega1 + 3]);

  // (13a) with the disturbance: R e3 = (cy sp cr + sy sr, sy sp cr - cy sr, cp cr).
  const S fz = S(p.kf) * (o1 + o2 + o3 + o4);
  const S spcr = sp * cr;
  for (int i = 0; i < 3; ++i) xdot[kX + i] = x[kVx + i];
  xdot[kVx + 0] = (fz * (cy * spcr + sy * sr) + d[0]) / p.mass_kg;
  xdot[kVx + 1] = (fz * (sy * spcr - cy * sr) + d[1]) / p.mass_kg;
  xdot[kVx + 2] = (fz * (cp * cr) + d[2]) / p.mass_kg - S(p.gravity_mps2);

  // (13b)-(14), with a = sin(roll) wy + cos(roll) wz shared by the roll and yaw rows.
  const S wx = x[kWx], wy = x[kWx + 1], wz = x[kWx + 2];
  const S a = sr * wy + cr * wz;
  xdot[kRoll] = wx + a * sp / cp;
  xdot[kPitch] = cr * wy - sr * wz;
  xdot[kYaw] = a / cp;

  // (15b) and (13c) with diagonal J: w x (J w) = ((Jzz-Jyy) wy wz, (Jxx-Jzz) wz wx, (Jyy-Jxx) wx
  // wy).
  const S jxx(p.jxx_kgm2), jyy(p.jyy_kgm2), jzz(p.jzz_kgm2);
  const S lkf = S(p.frame_diameter_m) * S(p.kf) / (S(2.0) * sqrt2<S>());
  const S tau_x = lkf * ((o3 + o4) - (o1 + o2));
  const S tau_y = lkf * ((o2 + o3) - (o1 + o4));
  const S tau_z = S(p.kt) * ((o2 + o4) - (o1 + o3));
  xdot[kWx + 0] = (tau_x - (jzz - jyy) * (wy * wz)) / jxx;
  xdot[kWx + 1] = (tau_y - (jxx - jzz) * (wz * wx)) / jyy;
  xdot[kWx + 2] = (tau_z - (jyy - jxx) * (wx * wy)) / jzz;

  // (16).
  const S* osq[4] = {&o1, &o2, &o3, &o4};
  for (int i = 0; i < 4; ++i) xdot[kOmega1 + i] = rotor_rate(x[kOmega1 + i], *osq[i], u[i]);
  // Integral action: i' = the held velocity error.
  if (has_integral())
    for (int j = 0; j < 3; ++j) xdot[kInt + j] = S(u[kErr + j]);
}

extern template void Quadrotor16Model::f<IntervalRaw>(const IntervalRaw*, const double*,
                                                      const IntervalRaw*, IntervalRaw*) const;

}  // namespace cavern::plugins

#endif  // CAVERN_PLUGINS_QUADROTOR16_MODEL_HPP
