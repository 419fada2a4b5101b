// Rigorous interval enclosure of the backup flow (robust mode of the `backup` filter).
//
// What is enclosed. The system x' = f(x, u(t), d(t)) where
//  - x(0) is anywhere in the initial box X0 (the estimate plus the host's bounds),
//  - d(t) is ANY measurable force history with every component in [-max_force_n, max_force_n]
//    (N, world; the vehicle's dynamics_interval takes this force box as its d input),
//  - u(t) is the NOMINAL trajectory's piecewise-constant input sequence (the paper's choice,
//    §III: the controller is fed the nominal state, the trajectory with d = 0 from the centre
//    of X0; see "What this does not guarantee" below).
// For every k the flow returns a box Xk that contains x(t_k) for every such x(0) and d, and a
// position box Pk that contains the position over the whole segment [t_k, t_k+1] (so the
// barrier check covers continuous time, not only the sample times).
//
// One step [t_k, t_k + h] (no truncation error is ever neglected; with substeps > 1 each
// nominal step is covered by that many enclosure steps of h / substeps, same input):
//  1. A priori enclosure. Find a box B with X_k + [0,h] f(B, u_k, D) contained in the
//     interior of B (guess from the previous step's derivative range, inflate, iterate up to
//     max_apriori_iters times). Then every solution from X_k stays in
//     E = X_k + [0,h] f(B) on the whole step: as long as x(s) is in B, x(t) = x(t_k) +
//     integral f lies in E, which is inside int(B), so the solution can never reach the
//     boundary of B. Tightened once: F = f(E), and E' = X_k + [0,h] F (still an enclosure,
//     since E is in B).
//     If no B is found the flow fails (ok = false); the filter treats that as unsafe.
//  2. Generic component: x_i(t_k+1) = x_i(t_k) + integral of f_i over the step, and f_i
//     stays in F_i, so X_k+1,i = X_k,i + h F_i (mean value of an integrand in a box).
//  3. Position (x[0..2], whose derivative is the velocity x[3..5], checked on probe states):
//     Taylor with integral remainder, p(t_k+h) = p + h v + integral (h - s) v'(s) ds, so
//     P_k+1 in P_k + h V_k + (h^2/2) F_v (weight h - s >= 0); intersected with the generic
//     bound. The segment box is P_k + [0,h] V_k + [0, h^2/2] F_v, intersected with E'.
//  4. Components with strong self-dependence (rotor speeds, |df_i/dx_i| T > 0.05): the
//     generic bound of 2. cannot contract a stable state (X + h f(X) over a box widens by
//     1 + h |df/dx| per step). Face bounds instead, a scalar comparison argument: with all
//     other components in E' (step 1), let S be E' with component i replaced by the slab
//     X_k,i.lo + [0,h] F_i and a = lower f_i(S). Then l(t) = X_k,i.lo + (t - t_k) a is a lower
//     bound of x_i on the step: whenever x_i(t) <= l(t), x_i(t) lies in the slab (it is >=
//     X_k,i.lo + h min(0, F_i.lo) by 1.), so x_i'(t) >= a = l'(t), and x_i - l, >= 0 at t_k,
//     can never become negative. Same for the upper bound with the upper face. Two
//     evaluations of f_i per such component and step; the result is intersected with 2.
//     Only f_i is needed, so these use the vehicle's dynamics_interval_component when it
//     has one (any enclosure of f_i over S is sound; quadrotor16's equals component i of
//     dynamics_interval bit for bit, so the boxes are the same as with the whole f, only
//     cheaper), else component i of dynamics_interval. A face is skipped when its f_i is
//     not finite (with the whole f it was skipped when any component was; the same on an
//     inclusion-isotone f, since S is inside E and f(E) was finite).
//  5. Scalar components (the vehicle's optional scalar_component_step, plugin_abi.h): a
//     component whose derivative depends on itself and the held u only is a scalar ODE,
//     whose solutions keep their order, so the vehicle can bound the two end points'
//     solutions with a higher-order step (quadrotor16: the rotor speeds, second-order Taylor
//     with the Lagrange remainder over E'). The result is intersected with 2., and such a
//     component needs no face bound (4. is skipped for it). In a braking transient the
//     first-order bounds of 2. and 4. cost about h^2 |g'| |g| per step on the rotor speeds,
//     which the thrust turns into position width; with the hook, 3 enclosure steps per 10 ms
//     give narrower boxes than 4 did with face bounds (tests/filters/interval_component_test).
// Every bound is computed with cavern::IntervalRaw (outward rounding) under ONE
// cavern::RoundingGuard held for the whole flow; this file is compiled with -frounding-math.
// The vehicle's dynamics_interval must be an inclusion-isotone interval extension of its f
// (natural interval extensions are). The double obstacle queries (box_distance) happen after
// the guard is released and are exact up to the double rounding of one distance (~1e-16 m).
//
// What this does NOT guarantee. The enclosure is exact for the system driven by the nominal
// input sequence u_k (an open-loop replay). The real closed loop feeds back its own state:
// u = k(x(t), v_b(x(t))). The enclosed set is therefore the reachable set of a different
// system: open loop, with no disturbance rejection, so the boxes grow like open-loop drift
// (typically larger than the closed-loop spread, which is why the paper's choice works in
// practice), but there is no theorem that the true closed-loop tube is inside it: a
// closed-loop trajectory may take a different input than the nominal one, and the
// difference is not bounded here. A sound closed-loop enclosure would need the controller
// evaluated over boxes (FACTS.md: it blows up with plain interval arithmetic) or a bound of
// the closed-loop contraction. The guarantee also assumes the prediction model equals the
// plant (no mismatch) and that the plant integrates the same continuous-time f.
#ifndef CAVERN_FILTERS_BACKUP_INTERVAL_FLOW_HPP
#define CAVERN_FILTERS_BACKUP_INTERVAL_FLOW_HPP

#include <vector>

#include "prediction.hpp"

namespace cavern::filters {

struct IntervalFlowConfig {
  std::vector<double> halfwidth;  // per state component: X0 = x_hat +- halfwidth
  double max_force_n = 0;         // disturbance box per axis (N)
  std::vector<bool> faces;        // components that get face bounds (empty = none)
  bool second_order_position = true;
  int max_apriori_iters = 8;
  // Enclosure steps per nominal step (same held u). The first-order a priori box costs
  // about h^2 |f| |df/dx| per step on fast states (rotor speeds in a transient), so a finer
  // enclosure step is much tighter; cost grows linearly.
  int substeps = 1;  // the backup filter's default is 3 (interval_substeps)
};

struct IntervalFlow {
  bool ok = false;
  size_t steps = 0;                        // steps enclosed (== nominal.steps when ok)
  std::vector<double> point_box;           // (steps + 1) * 6: position lo[3], hi[3] at t_k
  std::vector<double> seg_box;             // steps * 6: position box over [t_k, t_k+1]
  std::vector<cavern_interval> final_box;  // n intervals at t_steps
  double h_b_lower = -INFINITY;            // lower bound of h_b over the final box
  bool h_b_provided = false;               // false if the backup has no interval h_b
  int dynamics_evals = 0;                  // whole-f evaluations (dynamics_interval)
  int component_evals = 0;                 // dynamics_interval_component calls (face bounds)
  int scalar_steps = 0;                    // scalar_component_step results used
};

// Encloses the flow around `nominal` (which must start at x_hat). Holds one RoundingGuard.
void integrate_interval(const Predictor& pred, const NominalTrajectory& nominal,
                        const double* x_hat, const IntervalFlowConfig& cfg, IntervalFlow& out);

}  // namespace cavern::filters

#endif
