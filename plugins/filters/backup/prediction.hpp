// Nominal (double) closed-loop prediction shared by the `backup` and `gatekeeper` filters.
//
// A prediction integrates the prediction vehicle (the plant's plugin, possibly with a
// deliberately mismatched params patch) under its own velocity controller fed a velocity
// command schedule:
//   v(t) = v_hold            for t <  t_hold (rounded up to a whole number of steps),
//   v(t) = v_b(phi_t)        afterwards (the backup plugin's command at the predicted state).
// Integration: classical RK4 with step h, no disturbance unless a force is given (constant:
// the sampled tube, the observer and the push candidates of the backup filter; per step:
// its push_shape "turn"). The controller output u is
// sampled at the start of every step and held over it (zero-order hold), so the same
// piecewise-constant u sequence can be replayed by the interval flow (interval_flow.hpp),
// whose vehicle ABI takes a point input. The state is normalised (e.g. yaw wrap) after every
// step through the vehicle's normalize().
#ifndef CAVERN_FILTERS_BACKUP_PREDICTION_HPP
#define CAVERN_FILTERS_BACKUP_PREDICTION_HPP

#include <cavern/sdk.hpp>
#include <utility>
#include <vector>

namespace cavern::filters {

// A nominal trajectory: states at t_k = k h, k = 0..steps, and the command and input held
// over each step [t_k, t_k+1), k = 0..steps-1.
struct NominalTrajectory {
  size_t n = 0;  // state dim
  size_t m = 0;  // input dim
  double h = 0;  // step (s)
  size_t steps = 0;
  std::vector<double> x;  // (steps + 1) * n
  std::vector<double> u;  // steps * m
  std::vector<double> v;  // steps * 4

  const double* state(size_t k) const { return x.data() + k * n; }
  const double* input(size_t k) const { return u.data() + k * m; }
  const double* command(size_t k) const { return v.data() + k * 4; }
  const double* final_state() const { return state(steps); }
};

// The number of steps that cover a duration: ceil(duration / h) with a 1e-9 relative slack so
// that e.g. 1.5 / 0.01 gives 150 and not 151.
size_t steps_for(double duration, double h);

// How a vehicle's state components map to the kinematic quantities whose estimate bounds
// the host declares. Found by probing kinematics() with unit perturbations at the hover
// state: a component that moves only rpy is "attitude", only omega is "rate", and so on;
// a component that moves none of them (e.g. rotor speeds) is "other".
enum class StateRole { kPosition, kVelocity, kAttitude, kRate, kOther };

class Predictor {
 public:
  Predictor() = default;
  Predictor(VehicleRef vehicle, BackupRef backup);

  const VehicleRef& vehicle() const { return veh_; }
  const BackupRef& backup() const { return bk_; }
  size_t n() const { return veh_.n(); }
  double radius() const { return veh_.info().collision_radius_m; }
  const std::vector<StateRole>& roles() const { return roles_; }
  // True when f(x)[0..2] == x[3..5] was observed on probe states (position' = velocity);
  // enables the second-order position enclosure of the interval flow.
  bool position_rate_is_velocity() const { return pdot_is_v_; }
  // Components whose own derivative depends strongly on themselves (|df_i/dx_i| T > 0.05 at
  // the probe states, e.g. rotor speeds): the interval flow gives them face evaluations.
  // Heuristic choice only: the enclosure is rigorous either way.
  std::vector<bool> self_dependent(double horizon) const;

  // The sensed cloud a backup policy that looks at it (velocity_near) is given, at every step
  // of a prediction and in backup_velocity; null = none. The filters set it at the start of
  // every call (the cloud is fixed during a call); the pointer must outlive its use.
  void set_obstacles(const cavern_obstacles* obs) { obs_ = obs; }

  // Backup command at a state (4 numbers).
  void backup_velocity(const double* x, double* v_b) const {
    bk_.velocity(veh_.kinematics(x), v_b, obs_);
  }
  double backup_set(const double* x) const { return bk_.backup_set(veh_.kinematics(x)); }

  // Integrates from x0 with v_hold for t_hold, then the backup policy, for `duration` s in all,
  // under the force `force` (N, world; null = none) over the first force_steps steps (none
  // after them): constant with force_stride 0, else step k's force is force + k * force_stride
  // (a schedule of force_steps triples).
  void integrate(const double* x0, const double* v_hold, double t_hold, double duration, double h,
                 NominalTrajectory& out, const double* force = nullptr,
                 size_t force_steps = SIZE_MAX, size_t force_stride = 0) const;

  // Closed-loop drift of each state component: the position change after `tau` s of the
  // backup policy from hover, per unit of perturbation of component i (3 numbers per
  // component, finite difference with a relative step). Used to align the sampled tube's
  // initial-state corners with its disturbance corners.
  std::vector<double> drift_directions(double tau, double h) const;

 private:
  VehicleRef veh_;
  BackupRef bk_;
  const cavern_obstacles* obs_ = nullptr;
  std::vector<StateRole> roles_;
  std::vector<double> self_rate_;  // |df_i/dx_i| at the probe states (1/s)
  bool pdot_is_v_ = false;
};

// Estimate of the external force on the vehicle from the stream of state estimates, for a
// nominal prediction that carries it (the backup filter's force_observer_s). Over a sliding
// window of N control ticks, the force that explains the gap between the velocity change the
// estimates show and the one the model predicts without a force:
//   a_gap = [(v_k - v_{k-N}) - sum_{j=k-N}^{k-1} f_v(x_j, u_j, 0) (t_{j+1} - t_j)] / (t_k - t_{k-N}),
//   d_hat = G^-1 a_gap, clamped to [-max_force, max_force] per axis (the declared bound),
// where v and f_v are the velocity components of the estimate and of the model's f, u_j is the
// controller's output for the command the filter gave at tick j, and G = df_v/dd is found
// once by finite differences at hover (1/mass on the diagonal for a rigid body). The window
// averages the estimate noise: with the engine's bounded noise (velocity +-0.05 m/s,
// correlation 0.2 s) a 0.5 s window leaves about 0.1 N. It lags a changing force by about
// half the window. u_j is exact for the plant only when no later filter changes the command,
// which matters only for models whose velocity rate depends on u directly (quadrotor16's
// depends on the rotor speeds, which are part of the state). The tick times are those the
// filter was called at: when the window spans more than N control periods (a call was
// skipped because an earlier filter of the chain failed), each term is weighted by its own
// time step instead of dt, so the gap does not bias the estimate. A non-finite estimate is replaced by 0. Needs
// position' = velocity
// (Predictor::position_rate_is_velocity); the velocity components are x[3..5].
class ForceObserver {
 public:
  ForceObserver() = default;
  ForceObserver(const Predictor& pred, double window_s, double dt, double max_force_n);
  // The estimate (N, world) from the window that ends with this tick's x_hat (zero until N
  // ticks are recorded).
  const double* estimate(double t, const double* x_hat);
  // Records this tick once the filter has chosen its command.
  void record(const Predictor& pred, double t, const double* x_hat, const double* v_cmd);
  const double* force() const { return d_; }
  bool ready() const { return count_ >= window_; }

 private:
  size_t window_ = 0, count_ = 0;
  double dt_ = 0, max_force_ = 0;
  double ginv_[9] = {0};
  std::vector<double> v_, fv_;  // ring buffers, 3 per tick: velocity, model velocity rate
  std::vector<double> t_;       // ring buffer: tick time
  double d_[3] = {0, 0, 0};
};

// The point-cloud barrier of a position: distance to the nearest sensed point minus
// (collision radius + hard margin). +inf - r for an empty cloud.
inline double cloud_barrier(const cavern_obstacles* obs, const double* p, double inflate) {
  if (!obs || obs->count == 0 || !obs->nearest) return INFINITY;
  return obs->nearest(obs->ctx, p, nullptr) - inflate;
}
// min over the steps k = k0..steps of cloud_barrier(state k), with queries skipped where they
// cannot lower it. h is 1-Lipschitz in the position, so a chunk of 8 steps whose positions
// lie within R of its middle step's has h >= h(middle) - R at every step; chunks are visited
// by increasing bound and queried step by step only while the bound is below the smallest h
// found so far. The result is bit for bit the all-steps minimum (a 1e-9 m margin covers
// rounding), for 29% of the queries in Blend.PrunedNominalMinimumEqualsEveryStepsMinimum. If
// h is non-null (steps + 1 values) it gets every queried step's value and, for the others,
// their chunk's bound. chunks is scratch space.
// If extra is non-null, step k's inflation is inflate + extra[k] (extra non-decreasing in k,
// as flown_margin's: a chunk's bound then uses its last step's).
double min_cloud_barrier(const cavern_obstacles* obs, const NominalTrajectory& t, size_t k0,
                         double inflate, std::vector<std::pair<double, size_t>>& chunks,
                         double* h = nullptr, const double* extra = nullptr);
// extra[k] = per_m * (the path length flown from step k0 to step k on the segments flown
// faster than above_mps), 0 for k <= k0, for k = 0..steps (the backup filter's
// flown_margin_per_m and flown_margin_above_mps).
void flown_margin(const NominalTrajectory& t, size_t k0, double per_m, double above_mps,
                  std::vector<double>& extra);

inline double box_barrier(const cavern_obstacles* obs, const double* lo, const double* hi,
                          double inflate) {
  if (!obs || obs->count == 0 || !obs->box_distance) return INFINITY;
  return obs->box_distance(obs->ctx, lo, hi) - inflate;
}

}  // namespace cavern::filters

#endif
