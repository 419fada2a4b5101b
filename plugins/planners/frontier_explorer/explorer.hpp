// Explorer: the frontier exploration planner of the paper (§IV-D) as a plain class.
//
// Every scan is inserted into the OctoMap (OctoMapper); the cells it changed update the
// frontier set incrementally. On a replan the frontiers are clustered, clusters are ranked by
//   score = size_weight * ln(1 + size) - distance_weight * |centroid - position|
// (large and close first), and A* is run to the best-ranked targets in turn until one is
// reachable (with rank_by_path, one search towards the path_candidates best-ranked clusters
// re-ranks them by A* cost instead of the straight line and takes the best); the path is thinned, smoothed (centripetal Catmull-Rom) and tracked with the
// carrot. Replan triggers (replan_reason()):
//   near_end  the closest spline point is less than replan_near_end_m from the spline's end;
//   stale     the path is older than replan_period_s;
//   blocked   a newly occupied cell comes closer than collision_radius + margin / 2 to the
//             remaining spline (half the margin so the spline's corner cutting does not count);
//   stalled   (stall_s > 0) the path left to the current target has not become
//             stall_progress_m shorter for stall_s (a safety filter holding the vehicle at a
//             passage the planner's margin admits but the filter's does not): the target is
//             given up.
// A target that is unreachable, or still a frontier when the vehicle got there, is
// blacklisted (frontiers within blacklist_radius_m of it are ignored). done = 1 once
// min_scans_before_done scans are in and done_after_failures replans in a row find no
// cluster left to try (every cluster given up); a replan whose max_targets_per_replan
// attempts all fail while untried clusters remain is retried every retry_s with the next ones.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_EXPLORER_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_EXPLORER_HPP

#include <cavern/plugin_abi.h>

#include <algorithm>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "planners/frontier_explorer/astar.hpp"
#include "planners/frontier_explorer/frontiers.hpp"
#include "planners/frontier_explorer/map_tally.hpp"
#include "planners/frontier_explorer/octo_map.hpp"
#include "planners/frontier_explorer/spline.hpp"
#include "planners/frontier_explorer/tour.hpp"

namespace cavern::explore {

struct ExplorerParams {
  MapParams map;
  double collision_radius_m = 0.25;
  double clearance_margin_m = 0.2;
  double tight_clearance_margin_m = 0.0;  // 0 = off; else < clearance_margin_m (astar.hpp)
  double tight_cost = 3.0;
  double goal_tolerance_m = 0.6;  // A* goal: a traversable cell this close to the target
  bool horizontal_frontiers = false;  // frontiers.hpp: only horizontal unknown neighbours count
  double carrot_distance_m = 2.0;
  double carrot_max_chord_m = 0.15;  // carrot pulled back so the line to it hugs the spline
  double max_speed_mps = 5.0;
  double approach_gain = 1.5;  // 1/s: speed <= gain * distance left to the spline's end
  double carrot_gain = 1.5;    // 1/s: speed <= gain * distance to the carrot + min_speed_mps
  double max_lateral_accel_mps2 = 0;  // > 0: slow down ahead of bends (spline.hpp)
  double max_decel_mps2 = 3.0;        // deceleration assumed by that limit
  // Stop-ray limit (session 33; stop_ray_decel_mps2 0 = off): the speed is also at most
  // stop_speed_cap(run - stop_ray_buffer_m, decel, lag), where run = the least of
  // free_run(map, pos, velocity direction) - stop_ray_radius_m and (with a cloud and a radius
  // > 0) cloud_run(cloud, pos, velocity direction, stop_ray_radius_m): a stop straight on
  // from the velocity flown ends in space the map knows to be free and keeps the radius from
  // the sensed cloud. The bend limit looks at the spline; this looks where the vehicle is
  // actually going, which at a turn taken at speed is the outer wall (or space not yet seen).
  double stop_ray_decel_mps2 = 0;
  double stop_ray_lag_s = 0.3;
  double stop_ray_buffer_m = 0.25;
  double stop_ray_radius_m = 0.45;  // the collision radius plus the filter's hard margin
  // Below this speed (session 34; 0 = never) the ray follows the command's direction instead
  // of the velocity's: a slow vehicle's own stop is short, and the way it drifts (a force on a
  // hover) says nothing of where it is about to go.
  double stop_ray_command_below_mps = 0;
  // Rays of the tube (session 36; 0 = off): the run is also at most tube_run(map, pos, the
  // ray's direction, stop_ray_radius_m, stop_ray_tube_rays): a stop ends before the swept
  // tube leaves known free space, not just before its centre line does. A surface that the
  // scan has not yet seen beside the path (the VLP-16 sees +-15 deg) is unknown space there.
  // (Session 36 found the paper cave's closest passes were not such surfaces: README.)
  int stop_ray_tube_rays = 0;
  double min_speed_mps = 0.5;
  double replan_period_s = 10.0;
  double replan_near_end_m = 1.0;
  double retry_s = 1.0;
  double cluster_radius_m = 1.5;
  int min_cluster_size = 8;
  double size_weight = 1.0;
  double distance_weight = 0.1;  // 1/m
  bool rank_by_path = false;     // the score's distance is the A* cost (AStar::plan_best)
  int path_candidates = 12;      // best-ranked clusters compared by path cost
  // Information gain (session 28; gain_weight 0 = off): the gain_candidates best-ranked
  // clusters get gain_weight * ln(1 + gain) added to their score and are ranked again ahead of
  // the rest, where gain = the distinct unknown cells that rays from the cluster's target cell
  // pass before an occupied cell, within gain_range_m, over 32 azimuths at -10, 0 and +10 deg
  // of elevation (inside the LIDAR's fan). A frontier at a shadow or a crack the scans will
  // fill in anyway sees few unknown cells; the advancing edge of a gallery sees many.
  double gain_weight = 0;
  double gain_range_m = 5.0;
  int gain_candidates = 24;
  // Deferral (session 29; defer_cluster_size 0 = off): a cluster of fewer than
  // defer_cluster_size frontier cells whose target is more than defer_beyond_m away (straight
  // line) is ranked behind every other cluster, and left out of the target_distance "path"
  // search while any other is in it: it is taken only once nothing else is left. In the paper
  // cave such flights (30-60 cells, 20-110 m away) took a third of a run and found almost
  // nothing: small frontiers at walls that the scans close from afar (README).
  int defer_cluster_size = 0;
  double defer_beyond_m = 20.0;
  // With rank_by_path, a path search that runs out of max_expansions before reaching any of its
  // candidates falls back to directed A* towards each in rank order (up to
  // max_targets_per_replan, each given up when it fails). exhausted_gives_up (session 30, off
  // by default) gives them all up at once instead, as "exhausted": every one is farther by
  // path than the whole region searched. In the paper cave the directed searches never found
  // a target (8 of 8 over two runs) and each such replan cost about 13 s of CPU (README).
  bool exhausted_gives_up = false;
  // exhausted_flown (session 43, off by default): instead, route to them along the flown path
  // (FlownGraph, below): the candidates in order of their score with the distance taken
  // through the graph (|p - n_p| + D(n_p, n_g) + |n_g - g|, n the node nearest), each by the
  // graph's route to n_g and then A* from n_g to the goal, up to max_targets_per_replan; a
  // goal whose A* from n_g fails is given up (as that search's failure), the rest are not.
  // Before the vehicle has flown a node's spacing (no graph yet) they are given up as above.
  // A link between nodes not consecutive in flight is used only where the straight segment
  // has A*'s full clearance (AStar::segment_clear), so a route does not cut a corner.
  // In a paper-cave run the search from the vehicle ran out of expansions with every real
  // frontier 100 m and more away, they were all given up as exhausted, and the vehicle spent
  // the next 400 s among frontiers at walls (README).
  bool exhausted_flown = false;
  // tour_order (session 31, off by default): the tour_candidates best-ranked clusters (those
  // not deferred, of at least tour_min_cluster_size cells) are tried in the order of an open tour
  // from the vehicle through their targets, by straight-line length or along the flown path
  // (tour_flown; tour.hpp), by directed A* in turn; rank_by_path's search is not run. The score
  // still picks which clusters enter the tour when there are more.
  bool tour_order = false;
  int tour_candidates = 40;
  // only clusters of at least this many cells enter the tour; the smaller follow it in rank
  // order (the tour is blind to size: without this it flies to every small pocket near by)
  int tour_min_cluster_size = 0;
  // tour_flown: the tour's lengths run along the flown path (FlownGraph: a node a metre, links
  // within 1.5 m) from the node nearest each target, instead of the straight line
  bool tour_flown = false;
  int max_targets_per_replan = 6;
  int max_expansions = 200000;
  double waypoint_spacing_m = 1.0;
  double waypoint_max_deviation_m = 0;  // > 0: thin_path's max_deviation (spline.hpp); 0: off
  double shortcut_run_m = 0;            // > 0: astar.hpp's shortcut_path first, over runs this long
  bool relaxed_start_tight = false;     // AStarParams::relaxed_start_tight
  double spline_ds_m = 0.1;
  double blacklist_radius_m = 1.0;
  // A target reached that is still a frontier (unresolved: a crevice or a pocket the LIDAR
  // cannot see into from where A* can go) is given up with blacklist_radius_m around it, and
  // the cluster's other cells can re-form round a target a little further on. With this,
  // every cell of the cluster the target was taken from (as clustered then) stops counting
  // as a frontier for good; cells that become frontiers later are not affected. In the paper
  // cave (session 25, one seed) it did not raise the coverage at 28 min: the time there went
  // to targets resolved before they were reached, not to unresolved ones (README).
  bool unresolved_gives_up_cluster = false;
  bool replan_log = false;        // diagnostics: every replan and every give-up
  // Target commitment (both off by default; session 26). keep_target: at stale and blocked
  // replans the cluster that holds the current target, while that is still a frontier, is
  // tried first (directed A* to its target cell), so re-ranking does not turn the vehicle
  // between clusters of similar score. resolved_replan_s > 0: once the target being flown to
  // is no longer a frontier and the path is at least this old, replan at once (reason
  // "after_resolved"); the target is not given up, and the advancing frontier beyond it can
  // be taken again.
  bool keep_target = false;
  double resolved_replan_s = 0;
  // > 0: a spot (within blacklist_radius_m) where the target flown to stopped being a
  // frontier this many times is given up ("returned"; session 27). Frontiers there keep coming
  // back: a free cell on a wall that a later scan turns occupied and the next one free again,
  // with the unknown space behind the wall next to it, resolved from afar each time and never
  // worth the flight. 0 = off.
  int resolved_returns = 0;
  double stall_s = 0;             // 0 = off: give up a target after this long without progress
  double stall_progress_m = 1.0;  // progress: the path left to the target shrinks this much
  // No-go zones (0 = off): once the vehicle has stayed within stuck_radius_m of one point for
  // stuck_s while it had a path (held by the safety filter in front of a passage the planner's
  // clearance admits and the filter does not), balls of no_go_radius_m along the next
  // no_go_length_m of the spline ahead of it are never traversable again, and the target is
  // given up. The ball centres are spline samples every no_go_radius_m from no_go_radius_m +
  // 0.2 m past the closest sample to no_go_length_m + no_go_radius_m (4 balls by default,
  // covering 0.2-2.7 m ahead). Whatever the target: a planner cycling through targets beyond one passage
  // restarts the stall watchdog each time, not this one.
  double stuck_s = 0;
  double stuck_radius_m = 1.0;
  double no_go_radius_m = 0.5;
  double no_go_length_m = 2.0;
  // Up to this many times, where the explorer would report done while no-go balls exist, it
  // clears them instead and forgets every target given up except those reached and still a
  // frontier or returned (held, stalled, unreachable: the hold may have been for a while, and the
  // balls may be what cut the others off). 0: done as the balls leave it (session 22).
  int no_go_clears = 2;
  // Sealed in (session 40; 0 = off): balls placed while the target lay out of a dead end (the
  // way back) can leave the vehicle in a pocket with no way out. When a path search from the
  // vehicle expands every cell it can reach, fewer than no_go_sealed_cells, without reaching a
  // target while no-go balls are in it, the balls are cleared (no_go_sealed, not counted in
  // no_go_clears) and no target is given up at that replan: a search that cannot leave the
  // pocket says nothing about them. Off, every target is given up as no_path one replan after
  // another (path_candidates at a time) until done or no_go_clears clears them.
  int no_go_sealed_cells = 0;
  int done_after_failures = 3;
  int min_scans_before_done = 5;
  bool yaw_to_heading = true;
  double yaw_gain = 1.0;      // 1/s
  double max_yaw_rate = 1.5;  // rad/s
};

enum class ReplanReason { None, Initial, NearEnd, Stale, Blocked, Retry, Stalled, AfterResolved };
inline constexpr int kReplanReasons = 8;
const char* to_string(ReplanReason r);

// What set the commanded speed at a step (diagnostics "speed_limits"): the cap, the approach
// to the spline's end, the carrot, the bend limit, the stop ray; or no path (a hover while
// waiting for one). Where two limits give the same speed, the first in this order is named.
enum class SpeedLimit { Max, Approach, Carrot, Bend, StopRay, NoPath };
inline constexpr int kSpeedLimits = 6;

// Steps and the sum of the commanded speed, by the limit that set it: where the desired speed
// of a run goes (a mean desired speed below the cap is the sum of these).
struct SpeedLimitTally {
  size_t steps[kSpeedLimits] = {};
  double speed_sum[kSpeedLimits] = {};
  void add(SpeedLimit why, double speed) {
    ++steps[static_cast<int>(why)];
    speed_sum[static_cast<int>(why)] += speed;
  }
  // j["speed_limits"][name] = {"steps", "share" (of all steps counted), "mean_mps"}
  void diagnostics(nlohmann::json& j) const;
};

// The replanning rule on its own (tests): which trigger fires, in priority order
// blocked > near_end > stale (step() then checks stalled, stuck and after_resolved, in that
// order).
ReplanReason replan_reason(bool has_path, double t, double path_t0, double remaining_m,
                           bool blocked, const ExplorerParams& p);

// True if any of the occupied cells comes closer than `clearance` to the spline samples
// from index `from` on.
bool path_blocked(const OccupancyQuery& q, const std::vector<SplineSample>& samples, size_t from,
                  const std::vector<GridKey>& occupied, double clearance);

// The information gain of a view from `from` (ExplorerParams::gain_weight): the distinct
// unknown cells that rays from it pass before their first occupied cell, within range_m, over
// 32 azimuths at -10, 0 and +10 deg of elevation, sampled every half cell.
size_t view_gain(const OccupancyQuery& q, const Vec3& from, double range_m);

// The distance along the unit vector `dir` from `from` to the first cell, sampled every half
// cell, that is not free (occupied or unknown), or range_m if there is none within it. The
// cell holding `from` is not looked at (the vehicle is where it is).
double free_run(const OccupancyQuery& q, const Vec3& from, const Vec3& dir, double range_m);

// The least, over `rays` rays parallel to the unit vector `dir` at radius_m from `from`
// (evenly spread around it) and `rays` more at radius_m / 2 (between them), of the distance along
// the ray from its start to the last sample in free space before a cell that is not free, counted
// only once the ray has been in free space: a ray that starts in a wall or in space not yet seen
// and stays there is not blocked, one that leaves free space for it is. range_m if no ray is
// blocked within it. Samples every half cell. This is the tube that a vehicle of that radius sweeps
// flying straight on; it sees unknown space that the centre line (free_run) passes beside.
double tube_run(const OccupancyQuery& q, const Vec3& from, const Vec3& dir, double radius_m,
                int rays, double range_m);

// The distance along the unit vector `dir` from `from` to the first point closer to the cloud
// than radius_m, or than the clearance at `from` less kCloudRunTolerance if that is less (a
// vehicle already that close may go on as long as it comes no closer); range_m if there is
// none within it or the cloud is empty. Sphere tracing, sampled at least every min_step_m: the
// answer is a lower bound, within min_step_m of the first such point when the ray stays
// blocked that long.
inline constexpr double kCloudRunTolerance = 0.05;
double cloud_run(const cavern_obstacles& cloud, const Vec3& from, const Vec3& dir, double radius_m,
                 double range_m, double min_step_m = 0.1);

// The largest speed v >= 0 with v * lag_s + v^2 / (2 decel) <= distance_m (0 when distance_m
// <= 0): a stop from v, decelerating at decel after lag_s, stays within distance_m.
double stop_speed_cap(double distance_m, double decel_mps2, double lag_s);

struct Command {
  double v[4] = {0, 0, 0, 0};
  bool done = false;
};

class Explorer {
 public:
  explicit Explorer(const ExplorerParams& p);
  ~Explorer();

  // vel: the estimate's velocity, cloud: the sensed cloud (used by the stop-ray limit only)
  Command step(double t, const Vec3& pos, double yaw, const cavern_scan* scan,
               const Vec3& vel = {0, 0, 0}, const cavern_obstacles* cloud = nullptr);

  const OctoMapper& map() const { return *map_; }
  OctoMapper& map() { return *map_; }
  const Frontiers& frontiers() const { return frontiers_; }
  const CarrotTracker& tracker() const { return tracker_; }
  const std::vector<Vec3>& path() const { return path_; }
  size_t replans() const { return replans_; }
  size_t replans_for(ReplanReason r) const { return reason_count_[static_cast<int>(r)]; }
  bool done() const { return done_; }
  const std::vector<Vec3>& no_go() const { return no_go_; }  // no-go ball centres (stuck_s)
  double mapping_cpu_s() const { return tally_.cpu_s; }
  double planning_cpu_s() const { return plan_cpu_s_; }
  size_t scans() const { return tally_.scans; }
  size_t kept_targets() const { return kept_targets_; }
  size_t flown_routes() const { return flown_routes_; }
  double resolved_flight_s() const { return resolved_flight_s_; }
  std::string diagnostics_json() const;

 private:
  // keep: try the cluster holding the current target first (keep_target)
  bool replan(double t, const Vec3& pos, bool keep = false);
  bool blacklisted(const Vec3& p) const;
  // the least margin a path may keep: the tight one when it is on
  double path_margin() const {
    return p_.tight_clearance_margin_m > 0 ? std::min(p_.tight_clearance_margin_m, p_.clearance_margin_m)
                                           : p_.clearance_margin_m;
  }
  ExplorerParams p_;
  std::unique_ptr<OctoMapper> map_;
  Frontiers frontiers_;
  CarrotTracker tracker_;
  std::vector<Vec3> path_;
  struct GivenUp {
    Vec3 at;
    int why;  // one of the reasons below
  };
  std::vector<GivenUp> blacklist_;
  std::vector<Cluster> last_clusters_;
  std::vector<Cluster> clusters_;  // of the current frontier set
  bool clusters_stale_ = true;
  Vec3 target_{};
  std::vector<GridKey> target_members_;  // unresolved_gives_up_cluster: target_'s cluster
  size_t target_size_ = 0;
  bool target_resolved_ = false;  // target_ has stopped being a frontier since it was taken
  double resolved_flight_s_ = 0;  // time with a path to a resolved target
  size_t kept_targets_ = 0;       // keep_target: replans that kept the target's cluster
  double target_gain_ = -1;       // the target's view gain when taken (-1: not computed)
  bool target_routed_ = false;    // exhausted_flown: the target was taken by a flown route
  size_t flown_routes_ = 0;       // exhausted_flown: targets taken by a route along the flown path
  struct ResolvedSpot {
    Vec3 at;  // where the first target resolved there was
    int n;    // targets resolved within blacklist_radius_m of it
  };
  std::vector<ResolvedSpot> resolved_spots_;  // resolved_returns
  void note_resolved(const Vec3& target);
  std::unordered_set<uint64_t, PackedHash> dead_;  // unresolved_gives_up_cluster
  struct LogEntry {
    double t;
    std::string what;
    Vec3 at;
    size_t n;
    // replan rows: the replan's CPU, the part spent clustering frontiers, its A* expansions
    double cpu_ms = 0, cluster_ms = 0;
    size_t expansions = 0;
    double gain = -1;  // replan rows: the taken target's view gain (gain_weight), -1 if none
  };
  std::vector<LogEntry> log_;
  double now_ = 0;  // the time of the step being run (for the log)
  bool has_path_ = false, done_ = false, blocked_ = false;
  double path_t0_ = 0, last_attempt_t_ = -1e9;
  // stall watchdog: the target being watched, the shortest path left to it so far and when
  Vec3 stall_target_{};
  double stall_best_m_ = 0, stall_t0_ = 0;
  bool stall_watching_ = false;
  // stuck watchdog (stuck_s) and the no-go zones it left: ball centres, and their cells
  Vec3 stuck_anchor_{};
  double stuck_t0_ = 0;
  bool stuck_watching_ = false;
  std::vector<Vec3> no_go_;
  int no_go_cleared_ = 0;  // times the balls were cleared instead of reporting done
  int no_go_sealed_ = 0;   // times they were cleared because they sealed the vehicle in
  bool stuck(double t, const Vec3& pos);
  void clear_no_go();
  // The cells of the no-go balls that do not hold pos (a vehicle inside one can leave it).
  std::unordered_set<uint64_t> no_go_cells(const Vec3& pos) const;
  int failures_ = 0;
  size_t replans_ = 0, reason_count_[kReplanReasons] = {};
  MapTally tally_;  // scans inserted, rays, mapping CPU (insertion + frontier update)
  double plan_cpu_s_ = 0, plan_cpu_max_s_ = 0;
  double frontier_cpu_s_ = 0;
  size_t astar_calls_ = 0, astar_expansions_ = 0;
  size_t gain_evals_ = 0;  // view_gain calls (gain_weight)
  SpeedLimitTally speed_limits_;  // also gives stop_ray_capped_steps
  // defer_cluster_size: replans that put some cluster behind the others, and targets taken
  // from the deferred ones (nothing else left)
  size_t deferring_replans_ = 0, deferred_taken_ = 0, tour_changed_first_ = 0;
  FlownGraph flown_;  // tour_flown, exhausted_flown
  // why targets were given up: no traversable cell near it, A* found none, A* ran out of
  // expansions, reached and still a frontier, no progress towards it for stall_s, the
  // vehicle held in place for stuck_s on the way to it, resolved there resolved_returns times
  enum {
    kGoalInfeasible,
    kNoPath,
    kExhausted,
    kUnresolved,
    kStalled,
    kStuck,
    kReturned,
    kGiveUpReasons
  };
  size_t blacklist_why_[kGiveUpReasons] = {};
  void give_up(const Vec3& target, int why);
  static int failure_reason(const AStarResult& r);  // a failed search's give-up reason
  // True once the path left to target_ has not shrunk by stall_progress_m for stall_s.
  bool stalled(double t);
};

}  // namespace cavern::explore

#endif
