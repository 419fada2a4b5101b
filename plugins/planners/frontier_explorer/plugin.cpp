#include "planners/frontier_explorer/frontier_explorer.hpp"

#include "planners/frontier_explorer/map_params.hpp"

namespace cavern::plugins {

const ParamTable<FrontierExplorer::Params>& FrontierExplorer::param_table() {
  using P = Params;
  static const ParamTable<P> t = [] {
    std::vector<ParamEntry<P>> entries = explore::map_param_entries<P>();
    const std::vector<ParamEntry<P>> own{
        number("clearance_margin_m", &P::clearance_margin_m, "m",
               "path clearance beyond the collision radius", non_negative()),
        number("tight_clearance_margin_m", &P::tight_clearance_margin_m, "m",
               "narrower passages allowed at a cost with this margin (0 = off)", non_negative()),
        number("tight_cost", &P::tight_cost, "", "A* step cost factor in such passages",
               Range{1, 1000, false, false}),
        number("goal_tolerance_m", &P::goal_tolerance_m, "m",
               "A* reaches a target at a traversable cell this close to it", non_negative()),
        string("frontier_neighbours", &P::frontier_neighbours,
               "faces: a free cell with any unknown face neighbour is a frontier (the paper); "
               "horizontal: only the 4 horizontal ones count (floor and ceiling gaps next to "
               "the path are not targets)",
               {"faces", "horizontal"}),
        number("carrot_distance_m", &P::carrot_distance_m, "m", "carrot ahead of the closest point",
               positive()),
        number("carrot_max_chord_m", &P::carrot_max_chord_m, "m",
               "pull the carrot back so the line to it strays at most this much further from the "
               "spline than the vehicle is (0 = off)",
               non_negative()),
        number("max_speed_mps", &P::max_speed_mps, "m/s", "speed cap", Range{0, 50, true, false}),
        number("approach_gain", &P::approach_gain, "1/s", "speed <= gain * distance left",
               positive()),
        number("carrot_gain", &P::carrot_gain, "1/s",
               "speed <= gain * distance to the carrot + min_speed_mps", positive()),
        number("max_lateral_accel_mps2", &P::max_lateral_accel_mps2, "m/s^2",
               "slow down ahead of bends to this lateral acceleration (0 = off)", non_negative()),
        number("max_decel_mps2", &P::max_decel_mps2, "m/s^2",
               "deceleration assumed when slowing down ahead of bends", positive()),
        number("stop_ray_decel_mps2", &P::stop_ray_decel_mps2, "m/s^2",
               "cap the speed so that a stop along the velocity at this deceleration (after "
               "stop_ray_lag_s) ends stop_ray_buffer_m before the ray comes within "
               "stop_ray_radius_m of the sensed cloud or of the first map cell that is not "
               "known free (0 = off)",
               non_negative()),
        number("stop_ray_lag_s", &P::stop_ray_lag_s, "s",
               "response lag assumed before that stop decelerates", non_negative()),
        number("stop_ray_buffer_m", &P::stop_ray_buffer_m, "m",
               "distance that stop keeps beyond the radius", non_negative()),
        number("stop_ray_radius_m", &P::stop_ray_radius_m, "m",
               "clearance the stop's ray keeps (0: the map ray alone)", non_negative()),
        number("stop_ray_command_below_mps", &P::stop_ray_command_below_mps, "m/s",
               "below this speed the stop's ray runs along the command instead of the "
               "velocity (0 = never)",
               non_negative()),
        integer("stop_ray_tube_rays", &P::stop_ray_tube_rays, "",
                "rays parallel to the stop's ray at stop_ray_radius_m around it; the stop also "
                "ends before any of them leaves known free space (0 = off)",
                Range{0, 64, false, false}),
        number("min_speed_mps", &P::min_speed_mps, "m/s", "speed floor while tracking",
               non_negative()),
        number("replan_period_s", &P::replan_period_s, "s", "replan when the path is older",
               positive()),
        number("replan_near_end_m", &P::replan_near_end_m, "m",
               "replan when this close to the spline's end", non_negative()),
        number("retry_s", &P::retry_s, "s", "retry period while there is no path", positive()),
        number("cluster_radius_m", &P::cluster_radius_m, "m", "frontier cluster radius",
               positive()),
        integer("min_cluster_size", &P::min_cluster_size, "cells", "smaller clusters are ignored",
                Range{1, 1e6, false, false}),
        number("size_weight", &P::size_weight, "", "score weight of ln(1 + cluster size)",
               non_negative()),
        number("distance_weight", &P::distance_weight, "1/m", "score weight of the distance",
               non_negative()),
        string("target_distance", &P::target_distance,
               "euclidean: the score's distance is the straight line to the cluster (the paper); "
               "path: the A* cost to it, one search towards the path_candidates best-ranked "
               "clusters",
               {"euclidean", "path"}),
        integer("path_candidates", &P::path_candidates, "",
                "clusters compared by path cost per replan (target_distance path)",
                Range{1, 1000, false, false}),
        number("gain_weight", &P::gain_weight, "",
               "score weight of ln(1 + the unknown cells a view from the target sees; 0 = off)",
               non_negative()),
        number("gain_range_m", &P::gain_range_m, "m", "range of the information gain's rays",
               positive()),
        integer("gain_candidates", &P::gain_candidates, "",
                "best-ranked clusters whose information gain is computed per replan",
                Range{1, 1000, false, false}),
        integer("defer_cluster_size", &P::defer_cluster_size, "",
                "clusters smaller than this and farther than defer_beyond_m are taken only once "
                "no other is left (0 = off)",
                Range{0, 1e9, false, false}),
        number("defer_beyond_m", &P::defer_beyond_m, "m",
               "straight-line distance beyond which defer_cluster_size applies", non_negative()),
        string("exhausted_search", &P::exhausted_search,
               "target_distance path, when the search runs out of max_expansions before "
               "reaching any candidate: directed (A* towards each in rank order, up to "
               "max_targets_per_replan), give_up (give them all up as exhausted) or flown "
               "(route to them along the flown path, then A* from its node nearest the goal)",
               {"directed", "give_up", "flown"}),
        string("target_order", &P::target_order,
               "score: clusters tried in score order; tour: the tour_candidates best-ranked in "
               "the order of an open tour from the vehicle through their targets (lengths: "
               "tour_distance), by directed A* (target_distance's path search is not run)",
               {"score", "tour"}),
        integer("tour_min_cluster_size", &P::tour_min_cluster_size, "cells",
                "target_order tour: smaller clusters are left out of the tour and tried after "
                "it in rank order (0 = all enter it)",
                Range{0, 1e9, false, false}),
        string("tour_distance", &P::tour_distance,
               "target_order tour, its lengths: straight (the straight line) or flown (along "
               "the path flown so far, from the node nearest each target)",
               {"straight", "flown"}),
        integer("tour_candidates", &P::tour_candidates, "",
                "best-ranked clusters ordered by the tour per replan (target_order tour)",
                Range{2, 1000, false, false}),
        integer("max_targets_per_replan", &P::max_targets_per_replan, "", "A* attempts per replan",
                Range{1, 1000, false, false}),
        integer("max_expansions", &P::max_expansions, "", "A* node expansions per call",
                Range{1000, 1e8, false, false}),
        number("waypoint_spacing_m", &P::waypoint_spacing_m, "m", "spline waypoint spacing",
               positive()),
        number("waypoint_max_deviation_m", &P::waypoint_max_deviation_m, "m",
               "also keep a waypoint where the segment past it would stray this far from the "
               "A* path (0 = off: spacing alone)",
               non_negative()),
        number("shortcut_run_m", &P::shortcut_run_m, "m",
               "pull the A* path straight over runs of at most this length, through known free "
               "cells with the full clearance, before picking waypoints (0 = off)",
               non_negative()),
        string("start_relax_cost", &P::start_relax_cost,
               "full: A*'s cells near the start with only the relaxed clearance cost as full "
               "ones; tight: as tight ones, so paths keep the full clearance there where they "
               "can",
               {"full", "tight"}),
        number("spline_ds_m", &P::spline_ds_m, "m", "spline discretisation", positive()),
        number("blacklist_radius_m", &P::blacklist_radius_m, "m",
               "frontiers near a given-up target are ignored", non_negative()),
        string("unresolved_gives_up", &P::unresolved_gives_up,
               "target: a target reached that is still a frontier is given up with the "
               "frontiers within blacklist_radius_m; cluster: also every cell of the cluster it "
               "was taken from, which no longer counts as a frontier",
               {"target", "cluster"}),
        boolean("replan_log", &P::replan_log,
                "list every replan and every target given up in the diagnostics"),
        boolean("keep_target", &P::keep_target,
                "at stale and blocked replans, try the cluster that holds the current target "
                "first while it is still a frontier"),
        number("resolved_replan_s", &P::resolved_replan_s, "s",
               "replan once the target flown to is no longer a frontier and the path is this "
               "old (0 = off)",
               non_negative()),
        integer("resolved_returns", &P::resolved_returns, "",
                "give up a spot (blacklist_radius_m) where the target flown to stopped being a "
                "frontier this many times: frontiers that keep coming back there (0 = off)",
                Range{0, 1000, false, false}),
        number("stall_s", &P::stall_s, "s",
               "give up the target after this long without stall_progress_m of progress along "
               "the path (0 = off)",
               non_negative()),
        number("stall_progress_m", &P::stall_progress_m, "m",
               "how much shorter the path left to the target must become to count as progress",
               positive()),
        number("stuck_s", &P::stuck_s, "s",
               "once the vehicle has stayed within stuck_radius_m of a point this long with a "
               "path, give the target up and mark the next no_go_length_m of the path no-go "
               "(0 = off)",
               non_negative()),
        number("stuck_radius_m", &P::stuck_radius_m, "m", "how far the held vehicle may wander",
               positive()),
        number("no_go_radius_m", &P::no_go_radius_m, "m", "radius of the no-go balls", positive()),
        number("no_go_length_m", &P::no_go_length_m, "m",
               "length of the path ahead of a held vehicle covered by no-go balls", positive()),
        integer("no_go_clears", &P::no_go_clears, "",
                "times the no-go balls and the targets given up are cleared instead of done",
                Range{0, 1000, false, false}),
        integer("no_go_sealed_cells", &P::no_go_sealed_cells, "",
                "a search from the vehicle that expands all it can reach, fewer cells than "
                "this, and no target while no-go balls are in it: clear them instead of "
                "giving the targets up (0 = off)",
                Range{0, 1e9, false, false}),
        integer("done_after_failures", &P::done_after_failures, "",
                "replans without a reachable cluster before done", Range{1, 1000, false, false}),
        integer("min_scans_before_done", &P::min_scans_before_done, "",
                "never done before this many scans", Range{0, 1e6, false, false}),
        boolean("yaw_to_heading", &P::yaw_to_heading, "turn towards the direction of travel"),
        number("yaw_gain", &P::yaw_gain, "1/s", "yaw-rate gain", non_negative()),
        number("max_yaw_rate_radps", &P::max_yaw_rate_radps, "rad/s", "yaw-rate cap",
               non_negative())};
    entries.insert(entries.end(), own.begin(), own.end());
    return ParamTable<P>(std::move(entries));
  }();
  return t;
}

explore::ExplorerParams FrontierExplorer::to_explorer(const Params& p, double collision_radius_m) {
  explore::ExplorerParams e;
  e.map = p;
  e.collision_radius_m = collision_radius_m;
  e.clearance_margin_m = p.clearance_margin_m;
  e.tight_clearance_margin_m = p.tight_clearance_margin_m;
  e.tight_cost = p.tight_cost;
  e.goal_tolerance_m = p.goal_tolerance_m;
  e.horizontal_frontiers = p.frontier_neighbours == "horizontal";
  e.carrot_distance_m = p.carrot_distance_m;
  e.carrot_max_chord_m = p.carrot_max_chord_m;
  e.max_speed_mps = p.max_speed_mps;
  e.approach_gain = p.approach_gain;
  e.carrot_gain = p.carrot_gain;
  e.max_lateral_accel_mps2 = p.max_lateral_accel_mps2;
  e.max_decel_mps2 = p.max_decel_mps2;
  e.stop_ray_decel_mps2 = p.stop_ray_decel_mps2;
  e.stop_ray_lag_s = p.stop_ray_lag_s;
  e.stop_ray_buffer_m = p.stop_ray_buffer_m;
  e.stop_ray_radius_m = p.stop_ray_radius_m;
  e.stop_ray_command_below_mps = p.stop_ray_command_below_mps;
  e.stop_ray_tube_rays = p.stop_ray_tube_rays;
  e.min_speed_mps = p.min_speed_mps;
  e.replan_period_s = p.replan_period_s;
  e.replan_near_end_m = p.replan_near_end_m;
  e.retry_s = p.retry_s;
  e.cluster_radius_m = p.cluster_radius_m;
  e.min_cluster_size = p.min_cluster_size;
  e.size_weight = p.size_weight;
  e.distance_weight = p.distance_weight;
  e.rank_by_path = p.target_distance == "path";
  e.path_candidates = p.path_candidates;
  e.gain_weight = p.gain_weight;
  e.gain_range_m = p.gain_range_m;
  e.gain_candidates = p.gain_candidates;
  e.defer_cluster_size = p.defer_cluster_size;
  e.defer_beyond_m = p.defer_beyond_m;
  e.exhausted_gives_up = p.exhausted_search == "give_up";
  e.exhausted_flown = p.exhausted_search == "flown";
  e.tour_order = p.target_order == "tour";
  e.tour_candidates = p.tour_candidates;
  e.tour_min_cluster_size = p.tour_min_cluster_size;
  e.tour_flown = p.tour_distance == "flown";
  e.max_targets_per_replan = p.max_targets_per_replan;
  e.max_expansions = p.max_expansions;
  e.waypoint_spacing_m = p.waypoint_spacing_m;
  e.waypoint_max_deviation_m = p.waypoint_max_deviation_m;
  e.shortcut_run_m = p.shortcut_run_m;
  e.relaxed_start_tight = p.start_relax_cost == "tight";
  e.spline_ds_m = p.spline_ds_m;
  e.blacklist_radius_m = p.blacklist_radius_m;
  e.unresolved_gives_up_cluster = p.unresolved_gives_up == "cluster";
  e.replan_log = p.replan_log;
  e.keep_target = p.keep_target;
  e.resolved_replan_s = p.resolved_replan_s;
  e.resolved_returns = p.resolved_returns;
  e.stall_s = p.stall_s;
  e.stall_progress_m = p.stall_progress_m;
  e.stuck_s = p.stuck_s;
  e.stuck_radius_m = p.stuck_radius_m;
  e.no_go_radius_m = p.no_go_radius_m;
  e.no_go_length_m = p.no_go_length_m;
  e.no_go_clears = p.no_go_clears;
  e.no_go_sealed_cells = p.no_go_sealed_cells;
  e.done_after_failures = p.done_after_failures;
  e.min_scans_before_done = p.min_scans_before_done;
  e.yaw_to_heading = p.yaw_to_heading;
  e.yaw_gain = p.yaw_gain;
  e.max_yaw_rate = p.max_yaw_rate_radps;
  return e;
}

FrontierExplorer::FrontierExplorer(const Params& p, const cavern_host* host) {
  double r = 0.25;
  if (host && host->vehicle.vt) r = VehicleRef(host->vehicle).info().collision_radius_m;
  ex_ = std::make_unique<explore::Explorer>(to_explorer(p, r));
}

FrontierExplorer::~FrontierExplorer() = default;

void FrontierExplorer::plan(const cavern_planner_input& in, cavern_planner_output& out) {
  const auto& s = in.state;
  explore::Command c =
      ex_->step(in.t, {s.position[0], s.position[1], s.position[2]}, s.rpy[2], in.new_scan,
                {s.velocity[0], s.velocity[1], s.velocity[2]}, in.obstacles);
  for (int i = 0; i < 4; ++i) out.v_des[i] = c.v[i];
  out.done = c.done ? 1 : 0;
}

void FrontierExplorer::known(const double* pts, size_t n, uint8_t* out) {
  ex_->map().known(pts, n, out);
}

void FrontierExplorer::cell_state(const double* pts, size_t n, uint8_t* out) {
  ex_->map().cell_state(pts, n, out);
}

void FrontierExplorer::save_map(const std::string& path) { ex_->map().save(path); }

std::string FrontierExplorer::diagnostics() { return ex_->diagnostics_json(); }

}  // namespace cavern::plugins

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_PLANNER, cavern::plugins::FrontierExplorer, "frontier_explorer",
                       "1.0.0", "frontier exploration on an OctoMap: clusters, A*, spline, carrot")
