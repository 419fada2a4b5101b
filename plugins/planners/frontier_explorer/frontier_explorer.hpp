// Planner plugin `frontier_explorer`: frontier exploration on an OctoMap (paper §IV-D).
//
// Each LIDAR scan goes into an OctoMap (policy below); frontiers (free cells with an unknown
// 6-neighbour) are kept up to date around the cells each scan changed and clustered; the
// cluster with the best score = size_weight * ln(1 + size) - distance_weight * distance is
// the target; A* on the octree's finest level (26-neighbourhood) finds a path through free
// cells with collision_radius + clearance_margin_m clearance (or the tight margin, at a
// cost; unknown cells allowed only within 1 m of the vehicle and goal_tolerance_m + 0.2 m of
// the goal frontier); a centripetal Catmull-Rom spline through waypoints every
// waypoint_spacing_m smooths it; the command points at the
// carrot carrot_distance_m ahead of the closest spline sample (never moving backwards),
// at min(max_speed_mps, approach_gain * distance left, carrot_gain * distance to the carrot
// + min_speed_mps) and at least min_speed_mps; yaw rate
// turns towards the direction of travel. Replans: near the end of the spline, path older
// than replan_period_s, or a newly occupied cell within collision_radius + margin/2 of the
// remaining spline. done = 1 when no reachable frontier cluster is left (see explorer.hpp).
// The collision radius comes from the host's vehicle (0.25 m if there is no host).
//
// Params (all optional):
//   resolution_m          [m]    > 0, default 0.2: OctoMap leaf size
//   insert_max_range_m    [m]    >= 0, default 20: longer returns carve free space up to this
//                                range and add no occupied cell (0 = no limit)
//   miss_range_m          [m]    >= 0, default 10: rays without return carve free space this
//                                far ("dedup"/"early"; 0 = ignore misses)
//   insert_policy                "full" | "dedup" | "early", default "dedup" (octo_map.hpp)
//   prob_hit, prob_miss          OctoMap sensor model, default 0.7 / 0.4
//   clearance_margin_m    [m]    >= 0, default 0.2: path clearance beyond the collision radius
//   tight_clearance_margin_m [m] >= 0, default 0 (off): when > 0 (and < clearance_margin_m),
//                                A* may also pass cells with only this margin, each step into
//                                one costing tight_cost times its length (astar.hpp)
//   tight_cost                   >= 1, default 3
//   goal_tolerance_m      [m]    >= 0, default 0.6: A* reaches a target at any traversable cell
//                                this close to it (unknown cells allowed within + 0.2 m); a
//                                target with none is given up as goal_infeasible
//   frontier_neighbours          "faces" | "horizontal", default "faces" (the paper: any unknown
//                                face neighbour); "horizontal": only the 4 horizontal ones, so
//                                floor and ceiling gaps the fan leaves unseen are not targets
//   carrot_distance_m     [m]    > 0, default 2
//   carrot_max_chord_m    [m]    >= 0, default 0.15: the carrot is pulled back along the spline
//                                until the straight line to it stays this close to the spline
//                                (plus the vehicle's offset beyond it, fading: spline.hpp)
//                                (no corner cutting; 0 = plain 2 m carrot as in the paper)
//   max_speed_mps         [m/s]  > 0, default 5
//   approach_gain         [1/s]  > 0, default 1.5: slow down near the end of the spline
//   carrot_gain           [1/s]  > 0, default 1.5: speed <= carrot_gain * distance to the carrot
//                                + min_speed_mps (3.5 m/s with the full 2 m carrot; >= 2.25
//                                lets a straight stretch reach the 5 m/s cap)
//   max_lateral_accel_mps2 [m/s^2] >= 0, default 0 (off): when > 0, the speed is also at most
//                                what lets the vehicle slow down, at max_decel_mps2, to
//                                sqrt(max_lateral_accel_mps2 / curvature) at every spline
//                                sample within a stopping distance (from max_speed_mps) plus
//                                carrot_distance_m ahead (spline.hpp: bend_speed_limit)
//   max_decel_mps2        [m/s^2] > 0, default 3
//   stop_ray_decel_mps2   [m/s^2] >= 0, default 0 (off): when > 0, the speed is also at most
//                                the v with v * stop_ray_lag_s + v^2 / (2 stop_ray_decel_mps2)
//                                = run - stop_ray_buffer_m, run along the estimate's velocity
//                                being the least of the free run to the first map cell that
//                                is not known free less stop_ray_radius_m, and the run to the
//                                first point within stop_ray_radius_m of the sensed cloud: a
//                                stop straight on ends in space the map knows to be free and
//                                off the cloud (explorer.hpp: free_run, cloud_run,
//                                stop_speed_cap)
//   stop_ray_lag_s        [s]    >= 0, default 0.3
//   stop_ray_buffer_m     [m]    >= 0, default 0.25
//   stop_ray_radius_m     [m]    >= 0, default 0.45 (0: the map ray alone, no radius)
//   stop_ray_command_below_mps [m/s] >= 0, default 0 (never): below this speed the ray runs
//                                along the command's direction instead of the velocity's
//                                (a hovering vehicle's velocity points where the force
//                                pushes it, and its stop from there is short)
//   stop_ray_tube_rays           integer in [0, 64], default 0 (off): rays parallel to the
//                                stop's ray, stop_ray_radius_m from it, and as many at half
//                                that; the run is also at most where one of them leaves known
//                                free space, counted once it has been in it (explorer.hpp:
//                                tube_run): the tube the stop sweeps, not only its centre
//                                line, stays in known free space (session 36: no better in
//                                the paper cave, README)
//   min_speed_mps         [m/s]  >= 0, default 0.5
//   replan_period_s       [s]    > 0, default 10
//   replan_near_end_m     [m]    >= 0, default 1
//   retry_s               [s]    > 0, default 1: retry period while there is no path
//   cluster_radius_m      [m]    > 0, default 1.5
//   min_cluster_size             integer >= 1, default 8 (cells)
//   size_weight                  >= 0, default 1
//   distance_weight       [1/m]  >= 0, default 0.1
//   target_distance              "euclidean" | "path", default "euclidean": the distance in
//                                the score is the straight line to the cluster's target (the
//                                paper's "close"), or, with "path", the A* cost to it: one
//                                uniform-cost search towards the path_candidates best-ranked
//                                clusters picks the best score exactly among them
//                                (astar.hpp: plan_best), so a cluster behind a wall is not
//                                "close"
//   path_candidates              integer >= 1, default 12: clusters per search ("path")
//   gain_weight                  >= 0, default 0 (off): when > 0, the gain_candidates
//                                best-ranked clusters get gain_weight * ln(1 + gain) added to
//                                their score and are ranked again ahead of the rest; gain =
//                                the distinct unknown cells that 96 rays from the cluster's
//                                target (32 azimuths at -10, 0, +10 deg) pass before their
//                                first occupied cell within gain_range_m (explorer.hpp)
//   gain_range_m          [m]    > 0, default 5
//   gain_candidates              integer >= 1, default 24
//   defer_cluster_size           integer >= 0, default 0 (off): clusters of fewer cells whose
//                                target is farther than defer_beyond_m (straight line) are
//                                ranked behind all others and taken only once no other is
//                                left (explorer.hpp)
//   defer_beyond_m        [m]    >= 0, default 20
//   exhausted_search             "directed" | "give_up" | "flown", default "directed":
//                                target_distance "path", when the search runs out of
//                                max_expansions before reaching any candidate: directed A*
//                                towards each in rank order (up to max_targets_per_replan),
//                                give them all up as exhausted at once, or route to them
//                                along the flown path and A* from its node nearest the goal
//                                (explorer.hpp)
//   target_order                 "score" | "tour", default "score": clusters are tried in
//                                score order, or the tour_candidates best-ranked (those not
//                                deferred) in the order of an open tour from the vehicle
//                                through their targets, the shortest found by the lengths of
//                                tour_distance (tour.hpp), each by directed A* (explorer.hpp)
//   tour_candidates              integer >= 2, default 40
//   tour_min_cluster_size        integer >= 0, default 0: smaller clusters are left out of
//                                the tour and tried after it, in rank order
//   tour_distance                "straight" | "flown", default "straight": the tour's lengths
//                                are straight lines, or run along the path flown so far (a
//                                node a metre, linked to those within 1.5 m) from the node
//                                nearest each target (tour.hpp: FlownGraph)
//   max_targets_per_replan       integer >= 1, default 6: A* attempts per replan
//   max_expansions               integer >= 1000, default 200000: per A* call
//   waypoint_spacing_m    [m]    > 0, default 1
//   waypoint_max_deviation_m [m] >= 0, default 0 (off): a waypoint is also kept where the
//                                segment past it would stray this far from the A* path
//   shortcut_run_m        [m]    >= 0, default 0 (off): > 0 pulls the A* path straight
//                                (astar.hpp: shortcut_path) over runs of at most this length,
//                                through known free cells with the full clearance, before
//                                the waypoints are picked
//   start_relax_cost             "full" | "tight", default "full": A*'s cells within 1 m of
//                                the start with only the relaxed clearance cost as full cells,
//                                or as tight ones (astar.hpp)
//   spline_ds_m           [m]    > 0, default 0.1
//   blacklist_radius_m    [m]    >= 0, default 1
//   unresolved_gives_up          "target" | "cluster", default "target": a target reached
//                                that is still a frontier is given up with the frontiers
//                                within blacklist_radius_m of it, or ("cluster") also with
//                                every cell of the cluster it was taken from, which no longer
//                                counts as a frontier (explorer.hpp)
//   replan_log                   boolean, default false: diagnostics list every replan and
//                                every target given up ("replan_log")
//   keep_target                  boolean, default false: at stale and blocked replans, the
//                                cluster holding the current target (while it is still a
//                                frontier) is tried first (explorer.hpp)
//   resolved_replan_s     [s]    >= 0, default 0 (off): replan ("after_resolved") once the
//                                target flown to is no longer a frontier and the path is at
//                                least this old; the target is not given up
//   resolved_returns             integer >= 0, default 0 (off): a spot (within
//                                blacklist_radius_m) where the target flown to stopped being
//                                a frontier this many times is given up ("returned"):
//                                frontiers that keep coming back there (explorer.hpp)
//   stall_s               [s]    >= 0, default 0 (off): give up the target when the path left
//                                to it has not become stall_progress_m shorter for this long
//                                (replans to the same target do not restart the clock)
//   stall_progress_m      [m]    > 0, default 1
//   stuck_s               [s]    >= 0, default 0 (off): once the vehicle has stayed within
//                                stuck_radius_m of one point this long while it had a path
//                                (whatever the target), give the target up and make balls of
//                                no_go_radius_m along the next no_go_length_m of the spline
//                                ahead untraversable for A* (no-go zones; explorer.hpp)
//   stuck_radius_m        [m]    > 0, default 1
//   no_go_radius_m        [m]    > 0, default 0.5
//   no_go_length_m        [m]    > 0, default 2
//   no_go_clears                 integer >= 0, default 2: up to this many times, where it
//                                would report done while no-go balls exist, clear them and
//                                forget the targets given up (except those reached and still
//                                frontiers, and those returned) instead (explorer.hpp)
//   no_go_sealed_cells           integer >= 0, default 0 (off): a path search from the
//                                vehicle that expands every cell it can reach, fewer than
//                                this, and no target while no-go balls are in it: the balls
//                                sealed it in; clear them (no_go_sealed) and give up no
//                                target at that replan (explorer.hpp)
//   done_after_failures          integer >= 1, default 3
//   min_scans_before_done        integer >= 0, default 5
//   yaw_to_heading               boolean, default true
//   yaw_gain              [1/s]  >= 0, default 1
//   max_yaw_rate_radps    [rad/s] >= 0, default 1.5
//
// known(): 1 where OctoMap's search() finds a node (free or occupied); cell_state(): that
// node's state (CAVERN_CELL_*, occupied by OctoMap's threshold). save_map(): .bt.
// diagnostics() (stored once at the end of a run):
//   {"done", "path": [[x,y,z]...] (<= ~100), "spline": [...] (<= ~100), "carrot", "target",
//    "clusters": [{"c": [x,y,z], "n": cells}] (the 20 best of the last replan), "frontiers",
//    "blacklisted", "blacklist_reasons":
//    {"goal_infeasible","no_path","exhausted","unresolved","stalled","stuck","returned"},
//    "no_go_balls", "no_go_cleared", "no_go_sealed",
//    "replans", "replan_reasons": {"initial","near_end","stale","blocked","retry","stalled",
//    "after_resolved"}, "kept_targets" (keep_target), "flown_routes" (exhausted_search
//    "flown": targets taken by a route along the flown path), "resolved_flight_s" (time spent
//    with a path to a target that was no longer a frontier),
//    "dead_frontier_cells" (unresolved_gives_up "cluster"),
//    "replan_log" (replan_log): [[t, what, x, y, z, n, cpu_ms, cluster_ms, expansions,
//      gain]...],
//      what = the replan's reason with
//      the target taken (n: its cluster's size; "<reason>:kept" when keep_target kept the
//      target's cluster; "<reason>:flown" when exhausted_search "flown" routed to it along
//      the flown path; "<reason>:none" when no target was taken,
//      at the vehicle's position; "<reason>:sealed" when no_go_sealed_cells cleared the balls),
//      "give_up:<why>" with the target given up, or "resolved" at the first scan after which the
//      target being flown to is no longer a frontier; cpu_ms, cluster_ms (the part spent clustering
//      frontiers) and expansions (A* node expansions) are the replan's, 0 on the other rows,
//      gain the taken target's view gain (gain_weight > 0 and among the gain_candidates; -1
//      otherwise and on the other rows),
//    "map": {"resolution_m","nodes","memory_bytes"},
//    "mapping": {"policy","scans","rays_in","rays_traced","cpu_s","frontier_cpu_s",
//                "ms_per_scan","max_ms_per_scan"},      <- cpu_s is the engine's cpu_s.mapping
//    "planning": {"cpu_s","ms_per_replan","max_ms_per_replan","astar_calls","astar_expansions",
//                 "stop_ray_capped_steps", ...},
//    "speed_limits": {"max","approach","carrot","bend","stop_ray","no_path"}, each
//      {"steps","share","mean_mps"}: the steps at which that limit set the commanded speed
//      (explorer.hpp: SpeedLimit), their share of all steps with a command or a hover waiting
//      for a path, and the mean speed commanded at them}
// mapping.cpu_s is part of the planner call's time; subtract it to get pure planning.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_HPP

#include <cavern/sdk.hpp>
#include <memory>
#include <string>

#include "planners/frontier_explorer/explorer.hpp"

namespace cavern::plugins {

class FrontierExplorer {
 public:
  struct Params : explore::MapParams {  // the map params (map_params.hpp), then the planner's
    // A constructor, so that Params{} is not an aggregate with a base (g++ 12 then reports
    // the base's std::string as maybe-uninitialized).
    Params() = default;
    double clearance_margin_m = 0.2;
    double tight_clearance_margin_m = 0.0;
    double tight_cost = 3.0;
    double goal_tolerance_m = 0.6;
    std::string frontier_neighbours = "faces";
    double carrot_distance_m = 2.0;
    double carrot_max_chord_m = 0.15;
    double max_speed_mps = 5.0;
    double approach_gain = 1.5;
    double carrot_gain = 1.5;
    double max_lateral_accel_mps2 = 0;
    double max_decel_mps2 = 3.0;
    double stop_ray_decel_mps2 = 0;
    double stop_ray_lag_s = 0.3;
    double stop_ray_buffer_m = 0.25;
    double stop_ray_radius_m = 0.45;
    double stop_ray_command_below_mps = 0;
    int stop_ray_tube_rays = 0;
    double min_speed_mps = 0.5;
    double replan_period_s = 10.0;
    double replan_near_end_m = 1.0;
    double retry_s = 1.0;
    double cluster_radius_m = 1.5;
    int min_cluster_size = 8;
    double size_weight = 1.0;
    double distance_weight = 0.1;
    std::string target_distance = "euclidean";
    int path_candidates = 12;
    double gain_weight = 0;
    double gain_range_m = 5.0;
    int gain_candidates = 24;
    int defer_cluster_size = 0;
    double defer_beyond_m = 20.0;
    std::string exhausted_search = "directed";
    std::string target_order = "score";
    int tour_candidates = 40;
    int tour_min_cluster_size = 0;
    std::string tour_distance = "straight";
    int max_targets_per_replan = 6;
    int max_expansions = 200000;
    double waypoint_spacing_m = 1.0;
    double waypoint_max_deviation_m = 0;
    double shortcut_run_m = 0;
    std::string start_relax_cost = "full";
    double spline_ds_m = 0.1;
    double blacklist_radius_m = 1.0;
    std::string unresolved_gives_up = "target";
    bool replan_log = false;
    bool keep_target = false;
    double resolved_replan_s = 0;
    int resolved_returns = 0;
    double stall_s = 0;
    double stall_progress_m = 1.0;
    double stuck_s = 0;
    double stuck_radius_m = 1.0;
    double no_go_radius_m = 0.5;
    double no_go_length_m = 2.0;
    int no_go_clears = 2;
    int no_go_sealed_cells = 0;
    int done_after_failures = 3;
    int min_scans_before_done = 5;
    bool yaw_to_heading = true;
    double yaw_gain = 1.0;
    double max_yaw_rate_radps = 1.5;
  };
  static const ParamTable<Params>& param_table();
  static explore::ExplorerParams to_explorer(const Params& p, double collision_radius_m);

  FrontierExplorer(const Params& p, const cavern_host* host);
  ~FrontierExplorer();

  void plan(const cavern_planner_input& in, cavern_planner_output& out);
  void known(const double* pts, size_t n, uint8_t* out);
  void cell_state(const double* pts, size_t n, uint8_t* out);
  void save_map(const std::string& path);
  std::string diagnostics();

  explore::Explorer& explorer() { return *ex_; }

 private:
  std::unique_ptr<explore::Explorer> ex_;
};

}  // namespace cavern::plugins

#endif
