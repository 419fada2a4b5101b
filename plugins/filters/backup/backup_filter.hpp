// Filter plugin `backup`: the paper's backup-trajectory safety filter (§II-B, §IV-C), its
// interval-robust mode (§III, §IV-E) and a discrete-time-sound variant.
//
// Every control tick, from the estimate x_hat:
//  1. predict the closed loop under the backup policy: the prediction vehicle (the plant's
//     plugin, or the plant's params merged with `model`) with its velocity controller fed
//     the backup plugin's v_b, over horizon_s with step step_s (prediction.hpp: RK4, the
//     controller output held over each step);
//  2. h_T = min( min_k h(phi_tk), H_b ) (Eq. 9) with the point-cloud barrier
//     h = distance to the nearest sensed point - (collision radius + hard_margin_m), and
//     the backup-set term H_b = +inf when h_b(phi_T) >= 0, H_b = backup_set_scale * h_b(phi_T)
//     (< 0) otherwise. h_b is in the backup plugin's own units (stop_hover: not metres), so
//     it is used only for its sign: "h_T < 0 if the end state is not in S_b", as in the paper,
//     without letting an h_b of a different unit cap h_T (and so lambda) when the end state
//     is comfortably in S_b. Consequence: h_T is discontinuous where h_b(phi_T) crosses 0; with
//     a horizon long enough for the backup to settle this never happens near obstacles, and
//     the sound mode does not rely on continuity at all;
//  3. lambda = 1 - exp(-3 h_T / delta_m) (Eq. 23; 0 when h_T <= 0), and
//     v_safe = lambda v_in + (1 - lambda) v_b(x_hat) (Eq. 22); yaw rate blended the same way.
// Step 2 skips the queries that cannot lower min_k h (prediction.hpp: min_cloud_barrier, a
// Lipschitz bound per chunk of 8 steps); the minimum is the all-steps one, for 0.44x the
// filter CPU in a 120 s paper-cave run. Every step is queried on the ticks whose trajectory
// is written (traj_every and the host's request), so that the saved h values are exact.
//
// Robust mode (robust = true): step 1 becomes the rigorous interval enclosure of
// interval_flow.hpp (read its header for the argument and its limits: it encloses the flow
// driven by the NOMINAL input sequence, the paper's choice, not the true feedback loop).
// The initial box is x_hat +- the host's estimate bounds: position_m on x[0..2],
// velocity_mps on x[3..5], attitude_rad and rate_radps on the components that the vehicle's
// kinematics() maps to rpy and omega (found by probing), and other_state_rel_bound * |x_i|
// on every other component (rotor speeds of quadrotor16: the host declares no bound for
// them and the engine's estimate copies them exactly, as ESC telemetry would, so the default
// is 0; a 1% bound, ~5 rad/s at hover, already makes the open-loop attitude box grow by
// ~0.3 rad over 1.5 s). Disturbance: the box [-max_force_n, max_force_n]^3 N on the centre of mass.
// h over a segment = box_distance(position box of the segment) - (r + hard_margin_m), i.e.
// the distance from the box grown by the collision sphere (Minkowski sum) to the cloud;
// segments cover continuous time. H_b: with robust_backup_set = "nominal" (default) the
// nominal end state's h_b; with "box" the backup plugin's interval lower bound of h_b over
// the final box (nominal if the plugin has none). Why "nominal" by default: the enclosure is
// open loop (controller fed the nominal trajectory, disturbance not rejected), so under the
// scenario's 1 N bound the final velocity box of quadrotor16 is ~+-1.25 m/s wide after 1.5 s
// and can never fit stop_hover's 0.5 m/s S_b; "box" then makes h_T < 0 everywhere (the
// filter always brakes). The collision part is checked on the boxes in both cases. To save
// box queries, chunks of 8 segments are first checked as one hull box; a chunk whose hull
// has h >= 3 delta_m (lambda >= 0.9999) contributes that lower bound without refinement
// (conservative). The others are refined segment by segment in order of increasing hull
// h, skipping those whose hull h is already >= the minimum found (they cannot lower it):
// h_T is the same as with every chunk refined, for fewer queries.
//
// Discrete-time soundness (mode = "sound"). Proposition 1 is continuous-time; the engine
// holds v_safe for a whole control period, during which the blend can leave Omega. The sound
// mode evaluates the trajectory that will actually be flown: "v_safe held for control_dt,
// then the backup policy for horizon_s" and accepts lambda only if that whole trajectory has
// h_T >= sound_tolerance_m. It starts from the paper's lambda and, if rejected, bisects
// lambda in [0, lambda_paper] (bisection_steps halvings; the largest accepted value wins).
// If even lambda = 0 is rejected it applies the pure backup (the only fallback left).
// Invariant: if the trajectory accepted at tick k is safe and the plant follows the model,
// the state at tick k+1 lies on it, so the lambda = 0 candidate at k+1 (the tail of the
// accepted one, extended by control_dt inside S_b) is safe: h_T >= 0 at every tick by
// construction. The tolerance absorbs the integration mismatch between the prediction
// (step_s) and the plant (physics_dt). step_s should divide control_dt (default: equal).
// That argument needs the state at k+1 to lie on the accepted trajectory. In robust mode it
// does not: the candidate at k+1 starts from a fresh box around the new estimate, which is
// not inside the accepted tube's slice at t + control_dt (the estimate noise is independent
// from tick to tick, and the open-loop box of a pitching vehicle widens within a tick), and
// on wall_dash 473 of 600 ticks had h_T < 0 (session 13). sound_fallback = "committed"
// (default) keeps what the argument does give: the accepted trajectory is committed, and
// when even lambda = 0 is rejected the filter follows the committed trajectory's tail,
// replaying the backup commands the prediction used (the tube was computed for that input
// sequence, from a box that held the true state), as long as the tail re-checked against
// this tick's cloud (a new scan may show more of the wall) has the higher h_T. h_T is then
// the tail's: the certificate of the trajectory being flown. Once the tail has been flown to
// its end (T after the commit) only the fresh candidates are left. "backup" is the
// uncommitted variant: the pure backup from x_hat, h_T the fresh lambda = 0 candidate's.
// A certificate holds for the cloud it was checked on. A new scan's range noise brings
// points nearer than the old ones (3 cm Gaussian: up to 4 cm in
// ClosedLoop.SoundToleranceAbsorbsTheRangeNoiseOfNewScans), so sound_tolerance_m is also
// the reserve against it: 0.1 m removes those ticks there and on narrow_gap (README,
// session 19). Two causes are left that no reserve removes in general: a surface not
// sensed before (floor or ceiling, as the fan tilts) inside the tube, and the committed tail
// flown to its end while the vehicle, inside the tube, still drifts (S_b is not invariant
// under the bounded force for the open-loop tube).
// The tail is valid only if the plant got the committed command: the filter must be the
// last of the chain to change v_safe (a later geofence breaks it).
//
// Params (key, unit, default):
//  horizon_s              s     1.5      backup horizon T
//  step_s                 s     0        integration step; 0 = the host's control_dt
//  hard_margin_m          m     0.2      hard margin added to the collision radius in h
//  delta_m                m     0.3      Delta_m of Eq. 23 (paper: soft - hard margin)
//  robust                 -     false    interval-robust flow
//  mode                   -     "paper"  "paper" (Eq. 22-23) | "sound" (see above)
//  model                  -     {}       JSON merge patch on the plant's params for the
//                                        prediction model ({} = the plant itself)
//  traj_every             -     10       write the trajectory every N ticks (0 = never)
//  backup_set_scale       m     1        scale of h_b when h_b(phi_T) < 0 (see 2.)
//  other_state_rel_bound  -     0        robust: relative bound on non-kinematic states
//  interval_substeps      -     3        robust: enclosure steps per step_s (interval_flow.hpp)
//  bisection_steps        -     6        sound: halvings of lambda
//  sound_tolerance_m      m     0.01     sound: accepted trajectories have h_T >= this
//                                        (the reserve against new scans, see above)
//  sound_fallback         -     "committed" sound, when lambda = 0 is rejected: "committed"
//                                        (the committed tail, see above) | "backup"
//  sound_lambda_start     -     "paper"  sound: the first candidate and the top of the
//                                        bisection: "paper" (Eq. 23 on the pure backup's h_T)
//                                        | "reserve" (Eq. 23 on h_T - sound_tolerance_m,
//                                        so that lambda -> 0 as h_T -> the reserve)
//  robust_backup_set      -     "nominal" robust: "nominal" | "box", how h_b(phi_T) is checked
//  horizon_end            -     "fixed"  "fixed": T = horizon_s (the paper) | "settled": the
//                                        trajectory ends at the first step (after the held
//                                        part) where the nominal state has h_b >= settled_h_b,
//                                        at the latest at horizon_s (see below)
//  settled_h_b            -     0.9      h_b level that counts as settled (stop_hover: speed
//                                        <= 0.05 m/s, rates <= 6 deg/s, tilt <= 1.5 deg)
//  force_observer_s       s     0        > 0: nominal predictions carry the force estimated
//                                        over this window (see below; robust must be false)
//  force_observer_use     -     "min"    "min": the lower h_T of the predictions with and
//                                        without the estimated force | "estimate": the one
//                                        with it only
//  push_candidate         -     false    nominal only: each candidate is also predicted under
//                                        the corner of the declared force box along the
//                                        estimate's velocity, held constant (see below), and
//                                        the lowest h_T counts
//  push_shape             -     "corner" push_candidate's force: "corner" (the box corner,
//                                        from the start of the stop) | "turn" (the observed
//                                        force turning towards it, see below)
//  push_tau_s             s     0.5      push_shape turn: the force's correlation time
//  rate_lookahead_s       s     0        > 0: Eq. 23 is applied to h_T extrapolated this far
//                                        ahead at the rate it fell over rate_window_s (see
//                                        below; 0 = off, the paper's law)
//  rate_window_s          s     0.1      rate_lookahead_s: the window of the rate
//  flown_margin_per_m     m/m   0        > 0: the hard margin at each step of a trajectory
//                                        grows by this per metre flown to it (see below;
//                                        nominal only)
//  flown_margin_above_mps m/s   0.5      flown_margin_per_m: only steps flown faster count
//  sound_min_speed_mps    m/s   0        sound: a floor on the speed let through, for an
//                                        accepted trajectory (see below; 0 = off)
//  tube                   -     "interval" robust: "interval" (the rigorous open-loop
//                                        enclosure) | "sampled" (closed-loop corner runs, a
//                                        heuristic: see below)
//
// tube = "sampled" (robust only). The paper's interval tube is open loop: the controller is
// fed the nominal state, so nothing rejects the disturbance and the boxes grow like
// (F/m) t^2 / 2 (about +-1.3 m after 1.5 s under 1 N on quadrotor16), wider than a 3 m cave.
// The sampled tube keeps the feedback: besides the nominal run it integrates 8 closed-loop
// runs of the prediction model, one per corner s of {-1, 1}^3, each under the constant force
// s * max_force_n and from x_hat plus the estimate-box corner that drifts the same way (the
// sign of each component's offset is that of s . (its closed-loop position drift after
// 0.5 s from hover), found once by finite differences; components with no drift keep 0).
// The position box at t_k is the hull of the 9 runs' positions grown by position_m (the
// dynamics do not depend on the position), over a segment the hull of its two end boxes
// grown by h |dv| / 8 (the chord-to-arc gap of a step with bounded acceleration). h_b as
// with the interval tube: the nominal end state's (robust_backup_set = "nominal"), or the
// least over the 9 end states ("box"; under a constant corner force of sqrt(3) N,
// quadrotor16's velocity loop without integral action settles at ~0.7 m/s, outside
// stop_hover's 0.5 m/s S_b). This is NOT an enclosure: a disturbance that changes
// sign in step with the loop, or an initial state off the corners, can leave it. It is the
// sampling-based alternative §III mentions, measured (tests/filters/sampled_tube_test.cpp:
// random piecewise-constant forces and initial states inside the bounds, and the
// escapes), and checked by the ground truth in the campaigns.
//
// horizon_end = "settled". With a fixed T every check covers T seconds, even from a state
// that stops in a fraction of it, and the robust boxes keep growing after the nominal has
// stopped (under the 1 N bound about 0.4 m per axis in the last second, open loop). Ending the
// trajectory once the nominal has settled in the backup set is the same argument as a fixed
// T (Prop. 1 needs h along the trajectory until it is in S_b, and S_b invariant; the tail of
// a settled trajectory is settled at the same time, so the sound mode's invariant also
// holds), with the same caveat: what happens after the end (drift under a force) is not
// checked in either case. It shortens the robust tube at low speed, where a fixed T is most
// conservative.
// force_observer_s > 0 (nominal only, robust = false). The nominal prediction ignores the
// disturbance, so under the scenario's force its trajectories are optimistic: the nominal
// filter touched walls in the paper cave when a ~1 N push lasted through a stop. With the
// observer every candidate of a tick is also predicted under the force estimated from the
// last force_observer_s seconds of estimates (ForceObserver, prediction.hpp), held constant
// over the horizon and clamped to the declared bound, and the lower of the two h_T (with and
// without the force) counts, with its trajectory (force_observer_use = "min"; "estimate"
// uses the prediction with the force only). Taking the lower one matters: a lagging
// estimate of a random force that has turned since can point away from the wall, and with
// it alone the filter was less safe than without it on wall_dash (seeds 1-10: 4 contacts
// against 3). With max_force_n = 0 it is the nominal filter. A model-mismatch correction,
// not a guarantee: the force may change within the horizon.
// push_candidate (nominal only, session 33). The observer's estimate lags a random force that
// turns: in the paper cave (session 33, seed 1 at 1431.2 s, logged at 100 Hz) the 1 N-per-axis
// force swung within 0.3 s to (+0.9, +0.95) N, along the 4.7 m/s flight, just as the backup
// took over, and the stop ran about 0.5 m beyond every predicted one while h_T fell from 0 to
// -0.24 under the backup alone. With push_candidate every candidate is also predicted under
// the force F_a = max_force_n sign(v_a) for each axis a whose velocity component is at least
// a fifth of the speed (the box corner that lengthens a straight stop most; none below
// 0.1 m/s), for as long as the stop predicted without it takes to bring the velocity along
// the estimate's down to 0.1 m/s (held on, a constant force drifts every hover into the
// nearest wall: stop_hover has no integral action, and the steady drift never ends), and the
// lowest h_T of all the predictions counts, with its trajectory. A heuristic like the
// observer, not a bound: a force that changes within the horizon, or one that pushes
// sideways, is not covered; the robust mode is the enclosure.
// push_shape = "turn" (session 35). The corner push is the worst constant force from the
// first instant of the stop, where most of the stop's distance is flown; in the paper cave it
// made h_T jump from tick to tick, and it kept less distance on one seed of two (README).
// A force with correlation time tau (the scenario's bounded_random: per axis an
// Ornstein-Uhlenbeck process with standard deviation F/2, reflected at +-F) that is d0 now has,
// t seconds later, mean d0 exp(-t/tau) and standard deviation (F/2) sqrt(1 - exp(-2t/tau)).
// The turn candidate's force on axis a at t is that mean plus two standard deviations towards
// the stop, clamped to the box:
//   F_a(t) = clamp(d0_a exp(-t/tau) + w_a F sqrt(1 - exp(-2t/tau)), -F, F),
//   w_a = clamp(u_a / 0.2, -1, 1) (u: the estimate's unit velocity),
// with d0 the observer's estimate (0 without it), over the same steps as the corner push. It
// starts where the observer is, reaches the corner after about tau, and is continuous in the
// velocity's direction (the corner's sign flips are not). A heuristic like the corner.
// rate_lookahead_s > 0 (session 37). In the paper cave the closest passes came while h_T fell
// at 1-2.5 m/s towards a wall the scans had shown for seconds, with Eq. 23's lambda >= 0.85
// until h_T < 0.2 m (delta_m 0.3); the vehicle's lag then took h_T below 0 (session 36).
// With the look-ahead, lambda = Eq. 23 of min(h_T, h_T + tau dh_T/dt), tau = rate_lookahead_s,
// dh_T/dt = (h_T(t) - h_T(t - w)) / w over w = rate_window_s of the pure backup's h_T (both
// finite; else no look-ahead at that tick). It brakes in proportion to how fast h_T is
// falling, so a margin is paid only while approaching, not while flying along a wall (a
// static hard_margin_m is paid everywhere). A fall of h_T when a new scan shows a nearer point
// counts as a fast approach for w seconds. With the sound mode it lowers the starting lambda
// (the top of the bisection). A heuristic: it changes when the blend gives way, not what the
// sound mode certifies. Measured (README, session 37): on the command-ray small-cave stack,
// 0.2 s kept 0.2 m from the cloud on six seeds of six (two of six without it) at no extra
// CPU, and with the sound law at the 0.2 m margin the barrier positive on six of six (five
// without it), exploring faster; alone in the paper cave it did not keep 0.2 m.
// flown_margin_per_m > 0 (session 39, nominal only). With the sound law and the rate
// look-ahead the closest passes in the paper cave came at the end of stops from ~4 m/s begun
// with h_T ~+0.18: the stop under the observed force ended ~0.2 m nearer than its prediction
// (session 38, seed 2 at 756.8 s). A prediction's error grows along the stop (the force
// changes, the model differs), so step k's h uses hard_margin_m + c s_k, s_k the path length
// flown from the start of the trajectory to step k on the steps flown faster than
// flown_margin_above_mps, c = flown_margin_per_m: nothing at the start, most at the end of a
// long stop (s ~ v^2 / (2 a), so the margin grows like v^2). The speed floor keeps a hover's
// predicted drift under the observed force and the backup's slow retreat out of it: counted,
// they made the margin grow at a hover, and in the paper cave's narrow start (seed 3, 0.55-
// 0.65 m from the cloud) the vehicle could not leave it in 115 s (session 39). The committed
// tail is measured from where the vehicle is on it. A heuristic like the observer, not a
// bound.
// sound_min_speed_mps > 0 (session 41, sound only). With the reserve start, lambda -> 0 as
// the pure backup's h_T -> the reserve, whatever the command: where a passage's middle is
// about the reserve from the hard margin, the hover's h_T sits there and the blend lets
// almost nothing through, even along the passage, where flying costs the certificate no
// more than hovering. In the paper cave the vehicle was held so in passages about 1.1 m wide
// for 50-200 s of each 28-min run (session 40), the planner's stall and stuck rules giving
// up target after target behind them. With the floor, when the accepted v_safe is slower
// than it and v_in faster, the blend whose speed is the floor (the larger root of
// |lambda v_in + (1 - lambda) v_b| = floor) is also evaluated and taken if its trajectory
// has h_T >= sound_tolerance_m: a sound decision still (the same acceptance test), but no
// longer the smooth law near the reserve; towards a wall the floor's candidate is rejected
// once its stop would end inside the reserve.
// Diagnostics: h_T (m) of the applied trajectory (paper: the pure backup trajectory; sound:
// the accepted candidate), lambda, backup_active = (lambda < 0.5), trajectory samples with
// position boxes (robust) or points.
#ifndef CAVERN_FILTERS_BACKUP_BACKUP_FILTER_HPP
#define CAVERN_FILTERS_BACKUP_BACKUP_FILTER_HPP

#include <string>
#include <utility>
#include <vector>

#include "interval_flow.hpp"
#include "prediction.hpp"

namespace cavern::filters {

struct BackupParams {
  double horizon_s = 1.5;
  double step_s = 0.0;
  double hard_margin_m = 0.2;
  double delta_m = 0.3;
  bool robust = false;
  std::string mode = "paper";
  Json model = Json::object();
  int traj_every = 10;
  double backup_set_scale = 1.0;
  double other_state_rel_bound = 0.0;
  int bisection_steps = 6;
  double sound_tolerance_m = 0.01;
  std::string sound_fallback = "committed";
  std::string sound_lambda_start = "paper";
  std::string robust_backup_set = "nominal";
  int interval_substeps = 3;
  std::string horizon_end = "fixed";
  double settled_h_b = 0.9;
  std::string tube = "interval";
  double force_observer_s = 0.0;
  std::string force_observer_use = "min";
  bool push_candidate = false;
  std::string push_shape = "corner";
  double push_tau_s = 0.5;
  double rate_lookahead_s = 0.0;
  double rate_window_s = 0.1;
  double flown_margin_per_m = 0.0;
  double flown_margin_above_mps = 0.5;
  double sound_min_speed_mps = 0.0;
};

// Eq. 23: 1 - exp(-3 h / delta), 0 for h <= 0 (and for NaN).
inline double blend_lambda(double h_T, double delta) {
  if (!(h_T > 0)) return 0.0;
  return 1.0 - std::exp(-3.0 * h_T / delta);
}
// Eq. 22 on all four components.
inline void blend(double lambda, const double* v_in, const double* v_b, double* out) {
  for (int i = 0; i < 4; ++i) out[i] = lambda * v_in[i] + (1.0 - lambda) * v_b[i];
}

class BackupFilter {
 public:
  using Params = BackupParams;
  static const ParamTable<Params>& param_table();

  // Plugin constructor: the prediction model is the host's vehicle, or a patched copy.
  BackupFilter(const Params& p, const cavern_host* host);
  // Direct constructor for tests and benchmarks.
  BackupFilter(const Params& p, Predictor pred, const cavern_uncertainty& unc, double control_dt);

  void filter(const cavern_filter_input& in, cavern_filter_output& out);

  // One candidate: v_hold (may be null) for t_hold, then the backup, for t_hold + horizon.
  struct Evaluation {
    double h_T = -INFINITY;   // Eq. 9 with the H_b term
    double h_min = INFINITY;  // min over the samples / segments of h
    double h_b = -INFINITY;   // h_b of the end state (robust: lower bound)
    bool ok = false;          // false if the interval enclosure failed
  };
  // exact_steps: every per-step barrier value exact (the saved trajectory's h); otherwise
  // only h_min is (steps that cannot lower it keep a lower bound).
  Evaluation evaluate(const double* x_hat, const double* v_hold, double t_hold,
                      const cavern_obstacles* obs, bool exact_steps = true);

  const Params& params() const { return p_; }
  const Predictor& predictor() const { return pred_; }
  double step() const { return h_; }
  // The trajectory of the last decision (nominal states and, robust, the boxes); in sound
  // mode while a committed tail is followed, the committed trajectory from its start.
  const NominalTrajectory& nominal() const { return shown().nom; }
  const IntervalFlow& boxes() const { return shown().ivl; }
  // Sound mode: ticks at which the committed tail was followed.
  long tail_ticks() const { return tail_ticks_; }
  // sound_min_speed_mps: ticks at which the blend at that speed was taken.
  long min_speed_ticks() const { return min_speed_ticks_; }
  // The nominal trajectory of the last evaluate() call (the one whose h_T it returned).
  const NominalTrajectory& evaluated() const { return scratch_.nom; }
  int flows_last_tick() const { return flows_; }
  // force_observer_s > 0: the force estimated at the last tick (N); with use "min" the
  // prediction without it may be the one that counted.
  const double* force_estimate() const { return observer_.force(); }
  long ticks() const { return tick_; }

 private:
  struct Work {
    NominalTrajectory nom;
    IntervalFlow ivl;
    std::vector<double> h;  // per sample point (nominal) or point box (robust)
    std::vector<std::pair<double, size_t>> chunks;  // (lower bound of h, first step)
    std::vector<double> extra;                      // flown_margin_per_m: per step (m)
    std::vector<NominalTrajectory> samples;         // tube = sampled: the corner runs
    Evaluation ev;
  };
  void init();
  // evaluate() without the push candidate: the nominal prediction, or with the observer the
  // lower of it and the observed force's (force_observer_use), into scratch_.
  Evaluation evaluate_observed(const double* x_hat, const double* v_hold, double t_hold,
                               const cavern_obstacles* obs, bool exact_steps);
  // push_candidate: the force box's corner along the estimate's velocity into f (N) and that
  // velocity's direction into u; false below kPushMinSpeed (no push candidate then).
  bool push_force(const double* x_hat, double* f, double* u) const;
  static constexpr double kPushMinSpeed = 0.1;  // m/s
  static constexpr double kPushMinShare = 0.2;  // of the speed, for an axis to be pushed along
  // push_shape turn: the push's force at each of `steps` steps into push_schedule_ (3 each),
  // from the observer's estimate towards the box corner along the unit velocity u.
  void turn_schedule(const double* u, size_t steps);
  // evaluate() for one force (null = none) over the first force_steps steps, into w:
  // constant, or per step with force_stride 3 (Predictor::integrate).
  Evaluation evaluate_once(const double* x_hat, const double* v_hold, double t_hold,
                           const cavern_obstacles* obs, bool exact_steps, const double* force,
                           Work& w, size_t force_steps = SIZE_MAX, size_t force_stride = 0);
  // tube = sampled: fills w.ivl (boxes, h_b over the runs) from the corner runs.
  void sampled_tube(const double* x_hat, const double* v_hold, double t_hold, Work& w) const;
  void write_traj(cavern_filter_output& out) const;
  const Work& shown() const { return shown_committed_ ? committed_ : best_; }
  // Eq. 9's min with the backup-set term (header, 2.).
  double with_backup_set(double h_min, double h_b) const;
  // flown_margin_per_m: nom's per-step extra margin counted from step k0, into out; null
  // when off.
  const double* flown_extra(const NominalTrajectory& nom, size_t k0,
                            std::vector<double>& out) const;
  // Robust: min of h over the segment boxes k0.. of f (chunked, see the header); per-step
  // values into h (steps + 1, may be null).
  double tube_min(const cavern_obstacles* obs, const IntervalFlow& f, size_t k0, double inflate,
                  bool exact_steps, std::vector<std::pair<double, size_t>>& chunks,
                  double* h) const;
  // Sound, committed: h_T of the committed trajectory's tail at time t on this cloud, and its
  // step j; -inf when there is none (no commit, or flown to its end).
  double committed_tail(double t, const cavern_obstacles* obs, size_t* j);
  // sound_min_speed_mps: the blend weight above lambda at which |v_safe| (x, y, z) reaches
  // the floor, or lambda itself when v_safe is not slower than it or v_in not faster.
  double min_speed_lambda(double lambda, const double* v_in, const double* v_b) const;

  Params p_;
  Predictor pred_;
  cavern_uncertainty unc_{};
  double control_dt_ = 0.01;
  double h_ = 0.01;
  bool sound_ = false;
  bool commit_ = false;
  bool reserve_start_ = false;  // sound_lambda_start "reserve"
  bool settled_end_ = false;
  bool sampled_ = false;
  IntervalFlowConfig icfg_;
  // tube = sampled: per corner c (8), the disturbance corner (3) and the sign (-1, 0, 1) of
  // each state component's initial offset (n).
  std::vector<double> corner_force_, corner_sign_;
  bool observe_ = false, observe_min_ = true, push_turn_ = false;
  ForceObserver observer_;
  Work scratch_, best_, alt_, push_work_;
  std::vector<double> push_schedule_;  // push_shape turn (3 per step)
  // rate_lookahead_s: the pure backup's h_T of the last rate_window_s / control_dt ticks (a
  // ring indexed by tick_ % size, NaN until recorded).
  std::vector<double> rate_hist_;
  // Eq. 23's argument with the rate look-ahead: min(h, h + tau dh/dt); records h.
  double rate_extrapolated(double h);
  Work committed_;  // sound, committed: the last accepted trajectory
  bool has_commit_ = false;
  double commit_t_ = 0;           // the tick time it was accepted at
  bool shown_committed_ = false;  // the last decision is committed_ (else best_)
  size_t shown_from_ = 0;
  long tail_ticks_ = 0;
  long min_speed_ticks_ = 0;
  int flows_ = 0;
  long tick_ = 0;
};

}  // namespace cavern::filters

#endif
