// Planner plugin `waypoints`: straight segments between waypoints at a capped speed.
//
// The command points from the current position to the active waypoint with magnitude
// min(speed_mps, approach_gain * distance) (the gain slows the approach to the last waypoint
// only, unless slow_at_each is true). A waypoint counts as reached when the position is within
// arrival_radius_m; then the next becomes active. After the last one the planner commands
// hover and reports done (or starts over when loop is true).
//
// Params:
//   waypoints         [m]    array of [x, y, z], required, at least one
//   speed_mps         [m/s]  number > 0, default 2: speed cap
//   arrival_radius_m  [m]    number > 0, default 0.5
//   approach_gain     [1/s]  number > 0, default 1: speed = gain * distance near the end
//   slow_at_each             boolean, default false: slow down at every waypoint
//   loop                     boolean, default false: go round again instead of finishing
//   yaw_to_heading           boolean, default false: command a yaw rate towards the heading
//   yaw_gain          [1/s]  number >= 0, default 1
//   start_s           [s]    number >= 0, default 0: hover (zero command) before this time,
//                            e.g. until the LIDAR's first revolution has given the filters a cloud
// Diagnostics (JSON): {"active": i, "reached": n, "total": N, "reach_times_s": [...],
//                      "reach_errors_m": [...]} (distance to the waypoint when it was reached).
#ifndef CAVERN_PLUGINS_WAYPOINTS_HPP
#define CAVERN_PLUGINS_WAYPOINTS_HPP

#include <cavern/sdk.hpp>
#include <cmath>

namespace cavern::plugins {

class Waypoints {
 public:
  struct Params {
    std::vector<std::vector<double>> waypoints;
    double speed_mps = 2.0;
    double arrival_radius_m = 0.5;
    double approach_gain = 1.0;
    bool slow_at_each = false;
    bool loop = false;
    bool yaw_to_heading = false;
    double yaw_gain = 1.0;
    double start_s = 0;
  };
  static const ParamTable<Params>& param_table() {
    static const ParamTable<Params> t = [] {
      ParamTable<Params> tt{
          required(matrix("waypoints", &Params::waypoints, "m", "points to visit in order", 3)),
          number("speed_mps", &Params::speed_mps, "m/s", "speed cap", Range{0, 50, true, false}),
          number("arrival_radius_m", &Params::arrival_radius_m, "m", "reached within this",
                 positive()),
          number("approach_gain", &Params::approach_gain, "1/s", "speed/distance near the end",
                 positive()),
          boolean("slow_at_each", &Params::slow_at_each, "slow down at every waypoint"),
          boolean("loop", &Params::loop, "start over after the last waypoint"),
          boolean("yaw_to_heading", &Params::yaw_to_heading,
                  "turn towards the direction of travel"),
          number("yaw_gain", &Params::yaw_gain, "1/s", "yaw-rate gain", non_negative()),
          number("start_s", &Params::start_s, "s", "hover before this time", non_negative())};
      tt.with_check([](const Params& p, const std::string& base) {
        if (p.waypoints.empty())
          throw ParamError(base + "/waypoints: expected at least one waypoint");
      });
      return tt;
    }();
    return t;
  }
  Waypoints(const Params& p, const cavern_host*) : p_(p) {}

  void plan(const cavern_planner_input& in, cavern_planner_output& out) {
    const double* pos = in.state.position;
    for (double& v : out.v_des) v = 0;
    out.done = 0;
    if (finished_) {
      out.done = 1;
      return;
    }
    if (in.t < p_.start_s) return;
    double dist = distance_to(active_, pos);
    // Reach as many waypoints as lie within the radius this tick.
    while (dist <= p_.arrival_radius_m) {
      reach_times_.push_back(in.t);
      reach_errors_.push_back(dist);
      ++active_;
      if (active_ == p_.waypoints.size()) {
        if (!p_.loop) {
          finished_ = true;
          out.done = 1;
          return;
        }
        active_ = 0;
      }
      dist = distance_to(active_, pos);
    }
    const auto& w = p_.waypoints[active_];
    const bool last = !p_.loop && active_ + 1 == p_.waypoints.size();
    double speed = p_.speed_mps;
    if (last || p_.slow_at_each) speed = std::min(speed, p_.approach_gain * dist);
    for (int i = 0; i < 3; ++i) out.v_des[i] = speed * (w[static_cast<size_t>(i)] - pos[i]) / dist;
    if (p_.yaw_to_heading && std::hypot(out.v_des[0], out.v_des[1]) > 0.1) {
      double err = std::atan2(out.v_des[1], out.v_des[0]) - in.state.rpy[2];
      err = std::remainder(err, 2 * M_PI);
      out.v_des[3] = p_.yaw_gain * err;
    }
  }

  std::string diagnostics() const {
    Json j{{"active", active_},
           {"reached", reach_times_.size()},
           {"total", p_.waypoints.size()},
           {"reach_times_s", reach_times_},
           {"reach_errors_m", reach_errors_}};
    return j.dump();
  }

 private:
  double distance_to(size_t i, const double* pos) const {
    const auto& w = p_.waypoints[i];
    return std::hypot(w[0] - pos[0], w[1] - pos[1], w[2] - pos[2]);
  }
  Params p_;
  size_t active_ = 0;
  bool finished_ = false;
  std::vector<double> reach_times_, reach_errors_;
};

}  // namespace cavern::plugins

#endif
