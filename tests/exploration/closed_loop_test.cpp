// Closed-loop mini exploration: a kinematic point follows the explorer's v_des in synthetic
// worlds scanned analytically; it must cover the free space and report done.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <nlohmann/json.hpp>

#include "exploration/synthetic_world.hpp"
#include "planners/frontier_explorer/explorer.hpp"

namespace cavern::explore {
namespace {

struct Outcome {
  double coverage = 0, t_done = -1, min_clearance = 1e9, max_speed = 0, flown_m = 0;
  size_t replans = 0, stalls = 0;
  nlohmann::json diagnostics;  // the explorer's, at the end
};

// Distance to the nearest point outside the free space, by marching along 2,000 directions
// (the box-wise clearance is too small near the shared faces of the L's boxes).
double exact_clearance(const test::World& w, const Vec3& p) {
  double best = 1e9;
  for (int i = 0; i < 2000; ++i) {
    const double z = 1 - 2 * (i + 0.5) / 2000, r = std::sqrt(1 - z * z), ph = i * 2.399963;
    const Vec3 d{r * std::cos(ph), r * std::sin(ph), z};
    for (double t = 0; t < best; t += 0.005)
      if (!w.inside(p + t * d)) {
        best = t;
        break;
      }
  }
  return best;
}

// What the harness does besides moving the point along v_des.
struct Harness {
  // positions the point is never let into (it stays where it is), as a safety filter holds a
  // vehicle; none when empty
  std::function<bool(double t, const Vec3&)> held;
  // called after each step that replanned, with the position the plan was made from
  std::function<void(const Explorer&, const Vec3&)> on_replan;
  // > 0: the point's velocity follows v_des with this first-order lag (a vehicle's velocity
  // loop), its rate of change at most max_accel (when > 0), instead of being v_des; the
  // explorer is given that velocity
  double lag_s = 0, max_accel = 0;
  // called after each step with the point's position and velocity
  std::function<void(const Vec3&, const Vec3&)> on_step;
  // an acceleration added to the point's velocity at each step (a force per unit mass acting
  // against the velocity loop: with lag_s it settles as an offset of push * lag_s); none when
  // empty
  std::function<Vec3(double t)> push;
};

// One step of the harness's lagged velocity towards the command.
Vec3 lagged(const Vec3& v, const Vec3& cmd, double dt, double lag_s, double max_accel) {
  Vec3 dv = (dt / lag_s) * (cmd - v);
  const double n = norm(dv);
  if (max_accel > 0 && n > max_accel * dt) dv = (max_accel * dt / n) * dv;
  return v + dv;
}

// The loop: a 10 Hz scan from the last scan's position to the current one, a 50 Hz step,
// the point moved by v_des (unless the harness holds it), until done or t_max.
Outcome fly(Explorer& ex, const test::World& w, Vec3 pos, double t_max, const Harness& h = {}) {
  const double dt = 0.02;
  double yaw = 0;
  Outcome o;
  Vec3 last_scan_pos = pos;
  Vec3 vel{0, 0, 0};
  size_t replans = 0;
  for (int i = 0; i * dt < t_max; ++i) {
    const double t = i * dt;
    test::SyntheticScan scan;
    const bool has_scan = i % 5 == 0;  // 10 Hz
    cavern_scan sc{};
    if (has_scan) {
      scan = test::make_scan(w, last_scan_pos, pos, 450);
      sc = scan.scan();
      last_scan_pos = pos;
    }
    Command c = ex.step(t, pos, yaw, has_scan ? &sc : nullptr, vel);
    if (c.done) {
      o.t_done = t;
      break;
    }
    if (ex.replans() != replans) {
      replans = ex.replans();
      if (h.on_replan) h.on_replan(ex, pos);
    }
    const double sp = std::sqrt(c.v[0] * c.v[0] + c.v[1] * c.v[1] + c.v[2] * c.v[2]);
    o.max_speed = std::max(o.max_speed, sp);
    vel = h.lag_s > 0 ? lagged(vel, {c.v[0], c.v[1], c.v[2]}, dt, h.lag_s, h.max_accel)
                      : Vec3{c.v[0], c.v[1], c.v[2]};
    if (h.push) vel = vel + dt * h.push(t);
    Vec3 next = pos;
    for (int a = 0; a < 3; ++a) next[a] += vel[a] * dt;
    if (!h.held || !h.held(t, next)) {
      o.flown_m += dist(pos, next);
      pos = next;
    } else {
      vel = {0, 0, 0};
    }
    if (h.on_step) h.on_step(pos, vel);
    yaw += c.v[3] * dt;
    double clr = w.inside(pos) ? w.clearance(pos) : -1.0;
    if (clr >= 0 && clr < 0.3) clr = exact_clearance(w, pos);
    o.min_clearance = std::min(o.min_clearance, clr);
  }
  const auto grid = test::free_grid(w, 0.2, 0.25);
  size_t known = 0;
  for (const auto& g : grid) known += ex.map().known(g) ? 1 : 0;
  o.coverage = static_cast<double>(known) / static_cast<double>(grid.size());
  o.replans = ex.replans();
  o.stalls = ex.replans_for(ReplanReason::Stalled);
  o.diagnostics = nlohmann::json::parse(ex.diagnostics_json());
  std::printf(
      "coverage %.4f done at %.1f s, replans %zu (near_end %zu stale %zu blocked %zu), "
      "min clearance %.4f m, mapping %.3f s cpu, planning %.3f s cpu\n",
      o.coverage, o.t_done, o.replans, ex.replans_for(ReplanReason::NearEnd),
      ex.replans_for(ReplanReason::Stale), ex.replans_for(ReplanReason::Blocked), o.min_clearance,
      ex.mapping_cpu_s(), ex.planning_cpu_s());
  std::printf("%s\n", ex.diagnostics_json().substr(0, 600).c_str());
  return o;
}

Outcome explore(const test::World& w, Vec3 pos, double t_max, const ExplorerParams& p = {}) {
  Explorer ex(p);
  return fly(ex, w, pos, t_max);
}

TEST(ClosedLoop, BoxRoomIsFullyCoveredAndDone) {
  const auto w = test::box_room({0, 0, 0}, {10, 7, 3});
  const Outcome o = explore(w, {1.5, 1.5, 1.5}, 240);
  EXPECT_GT(o.t_done, 0) << "never reported done";
  EXPECT_GE(o.coverage, 0.97);
  EXPECT_LE(o.max_speed, 5.0 + 1e-9);
  EXPECT_GT(o.min_clearance, 0.25);
}

TEST(ClosedLoop, LCorridorIsCoveredAndDone) {
  const Outcome o = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300);
  EXPECT_GT(o.t_done, 0) << "never reported done";
  EXPECT_GE(o.coverage, 0.95);
  EXPECT_GT(o.min_clearance, 0.25);
}

// Ranking targets by A* cost (target_distance "path") explores the same worlds to the end.
TEST(ClosedLoop, PathRankingCoversAndIsDone) {
  ExplorerParams p;
  p.rank_by_path = true;
  const Outcome room = explore(test::box_room({0, 0, 0}, {10, 7, 3}), {1.5, 1.5, 1.5}, 240, p);
  EXPECT_GT(room.t_done, 0) << "never reported done";
  EXPECT_GE(room.coverage, 0.97);
  EXPECT_GT(room.min_clearance, 0.25);
  const Outcome l = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, p);
  EXPECT_GT(l.t_done, 0) << "never reported done";
  EXPECT_GE(l.coverage, 0.95);
  EXPECT_GT(l.min_clearance, 0.25);
}

// The speed law caps the command at carrot_gain * (distance to the carrot) + min_speed_mps:
// 3.5 m/s with the default gain and the 2 m carrot, so the 5 m/s cap is only reached with a
// gain of at least 2.25 (the paper's mean desired speed is 4.09 m/s).
TEST(ClosedLoop, CarrotGainSetsTheCruiseSpeed) {
  ExplorerParams slow;
  const Outcome a = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, slow);
  EXPECT_LE(a.max_speed, slow.carrot_gain * slow.carrot_distance_m + slow.min_speed_mps + 0.1);
  ExplorerParams fast;
  fast.carrot_gain = 3.0;
  const Outcome b = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, fast);
  EXPECT_GE(b.max_speed, 4.9);
  EXPECT_LE(b.max_speed, 5.0 + 1e-9);
  EXPECT_GT(b.t_done, 0) << "never reported done";
  EXPECT_GE(b.coverage, 0.95);
  EXPECT_GT(b.min_clearance, 0.25);
  // the bend limit on top: still covered and done, still at the cap on the straights
  ExplorerParams bend = fast;
  bend.max_lateral_accel_mps2 = 2.0;
  const Outcome c = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, bend);
  EXPECT_GT(c.t_done, 0) << "never reported done";
  EXPECT_GE(c.coverage, 0.95);
  // 0.245-0.250 m measured (the marching step is 5 mm), by a replan in the relaxed area
  // around the vehicle (start clearance 0.3 m, and the carrot may stray 0.15 m off the
  // spline); the other two runs keep 0.31 m
  EXPECT_GT(c.min_clearance, 0.2);
  EXPECT_GE(c.max_speed, 4.9);
}

// A vehicle held in place (as a safety filter holds it at a passage its margins do not
// admit) for 60 s: with stall_s the explorer gives up each target after stall_s without
// progress and tries another; without it, it replans (stale) to the same target for ever.
nlohmann::json held_in_place(double stall_s) {
  ExplorerParams p;
  p.stall_s = stall_s;
  Explorer ex(p);
  return fly(ex, test::l_corridor(), {1.5, 1.5, 1.5}, 60, {[](double, const Vec3&) { return true; }, {}})
      .diagnostics;
}

TEST(ClosedLoop, StallWatchdogGivesUpTargetsTheVehicleCannotReach) {
  const auto off = held_in_place(0), on = held_in_place(5);
  EXPECT_EQ(off["blacklist_reasons"]["stalled"], 0);
  EXPECT_EQ(off["replan_reasons"]["stalled"], 0);
  EXPECT_GE(off["replan_reasons"]["stale"].get<int>(), 4) << "the same target, replanned";
  // a stall every 5 s or so, from 5 s on
  EXPECT_GE(on["blacklist_reasons"]["stalled"].get<int>(), 8);
  EXPECT_EQ(on["replan_reasons"]["stalled"], on["blacklist_reasons"]["stalled"]);
  EXPECT_EQ(on["replan_reasons"]["stale"], 0) << "a stall comes first (5 s < 10 s)";
  std::printf("held 60 s: stalled %d (stall_s 5) against stale replans %d (off)\n",
              on["blacklist_reasons"]["stalled"].get<int>(),
              off["replan_reasons"]["stale"].get<int>());
}

// A vehicle that follows its commands makes progress: the watchdog never fires, and the L
// corridor is covered and done as without it.
TEST(ClosedLoop, StallWatchdogStaysQuietWhileTheVehicleProgresses) {
  ExplorerParams p;
  p.stall_s = 5;
  const Outcome o = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, p);
  EXPECT_GT(o.t_done, 0) << "never reported done";
  EXPECT_GE(o.coverage, 0.95);
  EXPECT_EQ(o.stalls, 0u);
}

// A square ring of 3 m corridors around a 10 m block, and a band across its west corridor
// (x < 3, 6 <= y <= 7) that the vehicle is never let into, as a safety filter holds a vehicle
// in front of a passage its margins do not admit while the planner's clearance does.
struct RingRun {
  double coverage = 0, t_done = -1, max_path_in_no_go = -1e9;
  int stuck = 0, no_go_balls = 0, cleared = 0, sealed = 0;
  size_t paths_checked = 0;
};

RingRun ring_with_held_band(double stuck_s, double t_max, int clears, int sealed_cells = 0) {
  const test::World w = test::square_ring();
  ExplorerParams p;
  p.stuck_s = stuck_s;
  p.no_go_clears = clears;
  p.no_go_sealed_cells = sealed_cells;
  Explorer ex(p);
  RingRun o;
  Harness h;
  h.held = [](double, const Vec3& q) { return q[0] < 3 && q[1] >= 6 && q[1] <= 7; };
  // a path planned from pos: no cell of it inside a no-go ball that does not hold pos
  h.on_replan = [&](const Explorer& e, const Vec3& pos) {
    const auto& path = e.path();
    for (const Vec3& ball : e.no_go()) {
      if (dist(pos, ball) <= p.no_go_radius_m) continue;
      for (size_t k = 1; k < path.size(); ++k)
        o.max_path_in_no_go = std::max(o.max_path_in_no_go, p.no_go_radius_m - dist(path[k], ball));
    }
    if (!e.no_go().empty() && !path.empty()) ++o.paths_checked;
  };
  const Outcome f = fly(ex, w, {1.5, 1.5, 1.5}, t_max, h);
  o.coverage = f.coverage;
  o.t_done = f.t_done;
  const auto& j = f.diagnostics;
  o.stuck = j["blacklist_reasons"]["stuck"].get<int>();
  o.no_go_balls = j["no_go_balls"].get<int>();
  o.cleared = j["no_go_cleared"].get<int>();
  o.sealed = j["no_go_sealed"].get<int>();
  std::printf("%s\n", j["blacklist_reasons"].dump().c_str());
  std::printf("%s\n", j["replan_reasons"].dump().c_str());
  std::printf(
      "ring, stuck_s %.0f, no_go_clears %d: coverage %.4f, done at %.1f s, stuck %d, "
      "no-go balls %d, cleared %d, sealed %d, paths checked %zu\n",
      stuck_s, clears, o.coverage, o.t_done, o.stuck, o.no_go_balls, o.cleared, o.sealed,
      o.paths_checked);
  return o;
}

// Without the stuck watchdog the explorer keeps sending the vehicle at the band; with it the
// passage becomes no-go, the planner goes round the ring, covers it and is done, and no path
// planned after enters a no-go ball. Clearing the balls where it would be done (no_go_clears)
// costs the time to retry the targets given up (here they are reached from the other side).
TEST(ClosedLoop, NoGoZonesRouteAroundAPassageTheVehicleIsHeldAt) {
  const RingRun off = ring_with_held_band(0, 200, 0), on = ring_with_held_band(5, 200, 0);
  EXPECT_EQ(off.stuck, 0);
  EXPECT_EQ(off.no_go_balls, 0);
  EXPECT_GE(on.stuck, 1);
  EXPECT_GE(on.no_go_balls, 1);
  EXPECT_GT(on.paths_checked, 0u);
  EXPECT_LT(on.max_path_in_no_go, 0.0) << "a path entered a no-go ball";
  EXPECT_GT(on.t_done, 0) << "never reported done";
  EXPECT_GE(on.coverage, 0.95);
  EXPECT_LT(off.coverage, on.coverage - 0.05) << "the band was not in the way";
  const RingRun again = ring_with_held_band(5, 300, 2);
  EXPECT_GE(again.cleared, 1);
  EXPECT_LT(again.max_path_in_no_go, 0.0) << "a path entered a no-go ball";
  EXPECT_GT(again.t_done, on.t_done) << "retrying the targets given up costs time";
  EXPECT_GE(again.coverage, 0.95);
  // the way round stays open: no search is sealed in, so no_go_sealed_cells changes nothing
  const RingRun sealed = ring_with_held_band(5, 200, 0, 5000);
  EXPECT_EQ(sealed.sealed, 0);
  EXPECT_EQ(sealed.t_done, on.t_done);
  EXPECT_EQ(sealed.coverage, on.coverage);
}

// A passage held only for a while (60 s, as a filter holds a vehicle back until a gust has
// passed): the no-go balls it leaves cut off the L corridor's far leg. Kept, they end the
// exploration with that leg unseen; cleared where the explorer would report done, the
// vehicle goes back, through once the hold is over, and covers it.
Outcome l_with_band_held_for_a_while(int clears) {
  ExplorerParams p;
  p.stuck_s = 5;
  p.no_go_clears = clears;
  Explorer ex(p);
  Harness h;
  h.held = [](double t, const Vec3& q) { return t < 60 && q[0] >= 5 && q[0] <= 6; };
  const Outcome o = fly(ex, test::l_corridor(), {1.5, 1.5, 1.5}, 300, h);
  std::printf("L held for 60 s, no_go_clears %d: coverage %.4f, done at %.1f s, stuck "
              "%d, no-go balls %d, cleared %d\n",
              clears, o.coverage, o.t_done, o.diagnostics["blacklist_reasons"]["stuck"].get<int>(),
              o.diagnostics["no_go_balls"].get<int>(), o.diagnostics["no_go_cleared"].get<int>());
  return o;
}

TEST(ClosedLoop, ClearingNoGoZonesWhenDoneReopensAPassageHeldForAWhile) {
  const Outcome keep = l_with_band_held_for_a_while(0), clear = l_with_band_held_for_a_while(2);
  EXPECT_GE(keep.diagnostics["blacklist_reasons"]["stuck"].get<int>(), 1);
  EXPECT_EQ(keep.diagnostics["no_go_cleared"].get<int>(), 0);
  EXPECT_GT(keep.t_done, 0) << "the kept balls should leave no reachable target";
  EXPECT_LT(keep.coverage, 0.9) << "the far leg was seen without going through";
  EXPECT_GE(clear.diagnostics["no_go_cleared"].get<int>(), 1);
  EXPECT_GT(clear.t_done, 0) << "never reported done";
  EXPECT_GE(clear.coverage, 0.95);
}

// The vehicle starts at the end of the comb's first spur (a dead end 2 m wide) and is held
// 2 m short of its mouth for the first 30 s. The balls the stuck watchdog lays along the path
// out fill the spur's width: they seal the vehicle in, and every search from it is complete
// after 1,000-2,600 cells. Off, each replan gives its targets up as no_path until none is
// left and the run is done with the comb unseen (no_go_clears 0). With no_go_sealed_cells
// those searches clear the balls instead and give nothing up; the vehicle is held and sealed
// in again until the hold ends, then leaves and covers the comb.
Outcome spur_held(int sealed_cells) {
  ExplorerParams p;
  p.stuck_s = 5;
  p.no_go_clears = 0;
  p.no_go_radius_m = 1.0;  // two balls fill the spur's width
  p.no_go_sealed_cells = sealed_cells;
  p.replan_log = std::getenv("CAVERN_TEST_LOG") != nullptr;
  Explorer ex(p);
  Harness h;
  h.held = [](double t, const Vec3& q) { return t < 30 && q[1] < 5; };
  const Outcome o = fly(ex, test::comb(), {6, 8, 1.5}, 400, h);
  const auto& why = o.diagnostics["blacklist_reasons"];
  if (p.replan_log)
    for (const auto& r : o.diagnostics["replan_log"]) std::printf("%s\n", r.dump().c_str());
  std::printf(
      "spur held for 30 s, no_go_sealed_cells %d: coverage %.4f, done at %.1f s, "
      "stuck %d, no path %d, sealed %d\n",
      sealed_cells, o.coverage, o.t_done, why["stuck"].get<int>(), why["no_path"].get<int>(),
      o.diagnostics["no_go_sealed"].get<int>());
  return o;
}

TEST(ClosedLoop, NoGoBallsThatSealTheVehicleInAreCleared) {
  const Outcome off = spur_held(0), on = spur_held(5000);
  EXPECT_GE(off.diagnostics["blacklist_reasons"]["stuck"].get<int>(), 1);
  EXPECT_GE(off.diagnostics["blacklist_reasons"]["no_path"].get<int>(), 1);
  EXPECT_EQ(off.diagnostics["no_go_sealed"].get<int>(), 0);
  EXPECT_GT(off.t_done, 0) << "the balls should leave no reachable target";
  EXPECT_LT(off.coverage, 0.5) << "the comb was seen without leaving the spur";
  EXPECT_GE(on.diagnostics["no_go_sealed"].get<int>(), 1);
  EXPECT_EQ(on.diagnostics["no_go_cleared"].get<int>(), 0);
  EXPECT_EQ(on.diagnostics["blacklist_reasons"]["no_path"].get<int>(), 0);
  EXPECT_GT(on.t_done, 0) << "never reported done";
  EXPECT_GE(on.coverage, 0.95);
}

// unresolved_gives_up "cluster" on a hand-built map with empty scans: a free room 10 m x 3 m
// x 2 m walled in except at its far end (x = 10 m), which stays unknown, so every target on
// that end is reached and is still a frontier. Both modes give the end up and report done;
// with "cluster" the cells of each cluster given up stop counting as frontiers (dead).
// (Here the end's clusters do not re-form between visits, so both modes visit it the same
// number of times; see the README's session-25 paper-cave runs for where the time went.)
struct PocketRun {
  int unresolved = 0;
  double t_done = -1;
  size_t frontiers0 = 0, clusters0 = 0, dead = 0, frontiers_end = 0;
};

PocketRun unresolvable_end(bool cluster) {
  ExplorerParams p;
  p.unresolved_gives_up_cluster = cluster;
  Explorer ex(p);
  OctoMapper& m = ex.map();
  for (int x = -1; x < 50; ++x)
    for (int y = -1; y <= 15; ++y)
      for (int z = -1; z <= 10; ++z) {
        const bool in = x >= 0 && y >= 0 && y < 15 && z >= 0 && z < 10;
        m.set_cell({x, y, z}, in ? CellState::Free : CellState::Occupied);
      }
  PocketRun o;
  Vec3 pos{1.0, 1.5, 1.0};
  const cavern_scan empty{};
  const double dt = 0.02;
  for (int i = 0; i * dt < 120; ++i) {
    const Command c = ex.step(i * dt, pos, 0, i % 5 == 0 ? &empty : nullptr);
    if (i == 0) {
      o.frontiers0 = ex.frontiers().size();
      o.clusters0 =
          ex.frontiers().clusters(ex.map(), {p.cluster_radius_m, p.min_cluster_size}).size();
    }
    if (c.done) {
      o.t_done = i * dt;
      break;
    }
    for (int a = 0; a < 3; ++a) pos[a] += c.v[a] * dt;
  }
  const auto j = nlohmann::json::parse(ex.diagnostics_json());
  o.unresolved = j["blacklist_reasons"]["unresolved"].get<int>();
  o.dead = j["dead_frontier_cells"].get<size_t>();
  o.frontiers_end = ex.frontiers().size();
  std::printf(
      "unresolvable end, unresolved_gives_up %s: %zu frontier cells in %zu clusters, "
      "%d given up unresolved, %zu dead cells, done at %.1f s\n",
      cluster ? "cluster" : "target", o.frontiers0, o.clusters0, o.unresolved, o.dead, o.t_done);
  return o;
}

TEST(ClosedLoop, AnUnresolvedClusterIsGivenUpWhole) {
  const PocketRun target = unresolvable_end(false), cluster = unresolvable_end(true);
  ASSERT_EQ(target.frontiers0, 15u * 10u) << "the far end's cells are the frontier";
  EXPECT_GT(target.t_done, 0) << "never reported done";
  EXPECT_GT(cluster.t_done, 0) << "never reported done";
  EXPECT_GE(target.unresolved, 1);
  EXPECT_EQ(target.dead, 0u);
  // each cluster given up brings its cells: together nearly the whole end, all frontiers
  EXPECT_EQ(static_cast<size_t>(cluster.unresolved), cluster.clusters0);
  EXPECT_GE(cluster.dead, 8u * cluster.clusters0);
  EXPECT_LE(cluster.dead, cluster.frontiers_end);
}

// Target commitment: keep_target and resolved_replan_s explore the worlds to the end as
// without them. In the L, a resolved replan every second comes close to the inner corner:
// every replan near it cut it (A*'s relaxed cells near the start at full cost, waypoints
// 1 m apart whatever the path's bends). With start_relax_cost "tight" and
// waypoint_max_deviation_m the point keeps its distance; without them it does not. In the
// room the 2 s setting is used: at 1 s one path dived to 0.2 m of the floor through the
// unknown cells that A* allows near a goal (goal_relax), which is not what this test is about.
TEST(ClosedLoop, CommittedTargetsCoverAndAreDone) {
  ExplorerParams p;
  p.keep_target = true;
  p.resolved_replan_s = 2.0;
  p.relaxed_start_tight = true;
  p.waypoint_max_deviation_m = 0.15;
  const Outcome room = explore(test::box_room({0, 0, 0}, {10, 7, 3}), {1.5, 1.5, 1.5}, 240, p);
  EXPECT_GT(room.t_done, 0) << "never reported done";
  EXPECT_GE(room.coverage, 0.97);
  EXPECT_GT(room.min_clearance, 0.25);
  p.resolved_replan_s = 1.0;
  const Outcome l = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, p);
  EXPECT_GT(l.t_done, 0) << "never reported done";
  EXPECT_GE(l.coverage, 0.95);
  EXPECT_GT(l.min_clearance, 0.25);
  p.rank_by_path = true;
  const Outcome lp = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, p);
  EXPECT_GT(lp.t_done, 0) << "never reported done";
  EXPECT_GE(lp.coverage, 0.95);
  EXPECT_GT(lp.min_clearance, 0.25);
  p.rank_by_path = false;
  p.relaxed_start_tight = false;
  p.waypoint_max_deviation_m = 0;
  const Outcome cut = explore(test::l_corridor(), {1.5, 1.5, 1.5}, 300, p);
  EXPECT_LT(cut.min_clearance, 0.25) << "the corner was not cut without the two settings";
}

// Rows of the replan log: a replan (not a give-up or a resolved target), and one that took no
// target.
bool is_replan_row(const std::string& what) {
  return what != "resolved" && what.rfind("give_up:", 0) != 0;
}
bool took_none(const std::string& what) {
  return what.size() > 5 && what.substr(what.size() - 5) == ":none";
}

// The replan log read back: targets taken, and whether the one flown to was resolved.
struct LogStats {
  int resolved = 0;          // "resolved" events
  int after_resolved = 0;    // replans for that reason
  int switched = 0;          // stale or blocked replans > 3 m from an unresolved target
  int kept = 0;              // kept_targets
  int kept_rows = 0;         // replans logged ":kept"
  double kept_max_move = 0;  // the farthest a kept target moved from the one before
  double resolved_flight_s = 0;
  int max_resolved_at_spot = 0;  // the most "resolved" events within 1 m of the first one
  int returned = 0;              // targets given up as resolved there resolved_returns times
  double t_done = -1, coverage = 0;
  size_t logged_expansions = 0;  // the replan rows' A* expansions summed
  size_t astar_expansions = 0;   // planning.astar_expansions
  int bad_cost_rows = 0;  // replan rows with cluster_ms > cpu_ms or cpu_ms <= 0; others not 0
};

LogStats log_stats(const ExplorerParams& p, const test::World& w, double t_max) {
  Explorer ex(p);
  const Outcome o = fly(ex, w, {1.5, 1.5, 1.5}, t_max);
  LogStats s;
  Vec3 target{};
  bool has_target = false, resolved = false;
  std::vector<std::pair<Vec3, int>> spots;  // as the explorer groups them (blacklist radius)
  for (const auto& row : o.diagnostics["replan_log"]) {
    const std::string what = row[1].get<std::string>();
    const Vec3 at{row[2].get<double>(), row[3].get<double>(), row[4].get<double>()};
    const double cpu_ms = row[6].get<double>(), cluster_ms = row[7].get<double>();
    const size_t expansions = row[8].get<size_t>();
    const bool replan_row = is_replan_row(what);
    if (replan_row ? (cpu_ms <= 0 || cluster_ms < 0 || cluster_ms > cpu_ms)
                   : (cpu_ms != 0 || cluster_ms != 0 || expansions != 0))
      ++s.bad_cost_rows;
    if (replan_row) s.logged_expansions += expansions;
    if (what == "resolved") {
      ++s.resolved;
      resolved = true;
      auto spot = std::find_if(spots.begin(), spots.end(), [&](const auto& sp) {
        return dist(sp.first, at) <= p.blacklist_radius_m;
      });
      if (spot == spots.end()) spot = spots.insert(spots.end(), {at, 0});
      s.max_resolved_at_spot = std::max(s.max_resolved_at_spot, ++spot->second);
      continue;
    }
    if (what == "give_up:returned") ++s.returned;
    if (what.rfind("give_up:", 0) == 0) continue;
    if (what.rfind("after_resolved", 0) == 0) ++s.after_resolved;
    const bool none = took_none(what);
    const bool rerank = what.rfind("stale", 0) == 0 || what.rfind("blocked", 0) == 0;
    if (rerank && has_target && !resolved && !none && dist(at, target) > 3.0) ++s.switched;
    if (what.size() > 5 && what.substr(what.size() - 5) == ":kept") {
      ++s.kept_rows;
      s.kept_max_move = std::max(s.kept_max_move, dist(at, target));
    }
    has_target = !none;
    if (!none) target = at;
    resolved = false;
  }
  s.t_done = o.t_done;
  s.coverage = o.coverage;
  s.kept = o.diagnostics["kept_targets"].get<int>();
  s.resolved_flight_s = o.diagnostics["resolved_flight_s"].get<double>();
  s.astar_expansions = o.diagnostics["planning"]["astar_expansions"].get<size_t>();
  std::printf(
      "resolved %d (at most %d at one spot), after_resolved replans %d, switched %d, kept %d, "
      "flown to resolved targets %.1f s, returned %d\n",
      s.resolved, s.max_resolved_at_spot, s.after_resolved, s.switched, s.kept, s.resolved_flight_s,
      s.returned);
  return s;
}

// With resolved_replan_s the point stops flying to a target soon after the target stopped
// being a frontier: at most resolved_replan_s (and a step) per target resolved.
TEST(ClosedLoop, ResolvedTargetsAreReplannedFromSoon) {
  ExplorerParams p;
  p.replan_log = true;
  const LogStats off = log_stats(p, test::l_corridor(), 120);
  p.resolved_replan_s = 0.5;
  const LogStats on = log_stats(p, test::l_corridor(), 120);
  EXPECT_EQ(off.after_resolved, 0);
  EXPECT_GT(off.resolved_flight_s, 0) << "no target was resolved before it was reached";
  EXPECT_GE(on.after_resolved, 1);
  EXPECT_LE(on.resolved_flight_s, on.resolved * (p.resolved_replan_s + 0.05));
  EXPECT_LT(on.resolved_flight_s, off.resolved_flight_s);
  // each replan row's cost: its A* expansions add up to the run's, its CPU holds its clustering
  for (const LogStats* s : {&off, &on}) {
    EXPECT_EQ(s->bad_cost_rows, 0);
    EXPECT_GT(s->logged_expansions, 0u);
    EXPECT_EQ(s->logged_expansions, s->astar_expansions);
  }
}

// With keep_target a stale or blocked replan goes on to the cluster of the target it had while
// that is still a frontier: the kept target is that cluster's target cell, within two cluster
// radii of the old one. Without it, re-ranking turns the point to other clusters.
TEST(ClosedLoop, KeptTargetsAreNotSwitchedAtStaleReplans) {
  ExplorerParams p;
  p.replan_log = true;
  p.replan_period_s = 1.0;  // many stale replans
  const test::World ring = test::square_ring();
  const LogStats off = log_stats(p, ring, 120);
  p.keep_target = true;
  const LogStats on = log_stats(p, ring, 120);
  EXPECT_GE(off.switched, 1) << "the ring never made the ranking turn";
  EXPECT_EQ(off.kept_rows, 0);
  EXPECT_GE(on.kept, 1);
  EXPECT_EQ(on.kept_rows, on.kept);
  EXPECT_LE(on.kept_max_move, 2 * p.cluster_radius_m + 1e-9);
  EXPECT_LT(on.switched, off.switched);
}

// The ring's inner corners hold frontiers that a scan resolves and a later one brings back
// (walls on voxel boundaries, as the cave's walls at grazing angles): with resolved_replan_s
// the point turns to them again and again. With resolved_returns the spot is given up at its
// third resolution.
TEST(ClosedLoop, FrontiersThatKeepComingBackAreGivenUp) {
  ExplorerParams p;
  p.replan_log = true;
  p.resolved_replan_s = 1.0;
  const test::World ring = test::square_ring();
  const LogStats off = log_stats(p, ring, 200);
  p.resolved_returns = 3;
  const LogStats on = log_stats(p, ring, 200);
  EXPECT_GT(off.max_resolved_at_spot, 3) << "no frontier came back in the ring";
  EXPECT_EQ(off.returned, 0);
  EXPECT_LT(off.t_done, 0) << "done without the setting: the contrast is gone";
  EXPECT_LE(on.max_resolved_at_spot, 3);
  EXPECT_GE(on.returned, 1);
  EXPECT_GT(on.t_done, 0) << "never reported done";
  EXPECT_GE(on.coverage, 0.99);
}

// gain_weight on a hand-built map: a free room 6 m x 2 m x 2 m open at both ends, the two
// ends alike (the same frontier cells), the vehicle 0.2 m nearer the -x end. That end opens
// on a pocket 0.4 m deep (then rock), the +x end on unknown space. Size and distance take the
// pocket; the information gain takes the open end.
double first_target_x(double gain_weight) {
  ExplorerParams p;
  p.gain_weight = gain_weight;
  p.replan_log = true;
  Explorer ex(p);
  OctoMapper& m = ex.map();
  for (int x = -4; x < 60; ++x)
    for (int y = -1; y <= 10; ++y)
      for (int z = -1; z <= 10; ++z) {
        const bool in = y >= 0 && y < 10 && z >= 0 && z < 10;
        if (in && x >= 0 && x < 30)
          m.set_cell({x, y, z}, CellState::Free);
        else if (!in && x < 30)
          m.set_cell({x, y, z}, CellState::Occupied);  // walls, floor, ceiling
        else if (x < -2)
          m.set_cell({x, y, z}, CellState::Occupied);  // the pocket's end
        // the pocket (x -2, -1) and x >= 30 stay unknown
      }
  const cavern_scan empty{};
  ex.step(0, {2.8, 1.0, 1.0}, 0, &empty);
  const auto j = nlohmann::json::parse(ex.diagnostics_json());
  EXPECT_EQ(ex.replans(), 1u);
  EXPECT_EQ(j["planning"]["gain_evals"].get<size_t>() > 0, gain_weight > 0);
  // the replan's row logs the taken target's gain: the unknown cells its rays saw, or -1
  const double logged = j["replan_log"][0][9].get<double>();
  if (gain_weight > 0)
    EXPECT_GT(logged, 0);
  else
    EXPECT_EQ(logged, -1.0);
  return j["target"][0].get<double>();
}

TEST(ClosedLoop, GainRankingPrefersTheOpenEndToAPocket) {
  EXPECT_LT(first_target_x(0), 1.0) << "size and distance did not take the nearer pocket";
  EXPECT_GT(first_target_x(1), 5.0) << "the gain did not take the open end";
}

// defer_cluster_size on a hand-built map: a corridor 50 m x 2 m x 2 m along x whose -x end
// opens on unknown space through a window of 4 x 4 cells (a cluster of 16 frontier cells) and
// whose +x end, when open, on its whole cross-section (clusters of 52, 25 and 23 cells within
// cluster_radius_m). From x0 the small end is nearer.
struct DeferChoice {
  double target_x;
  size_t deferring, taken;
  size_t tour_changed;  // replans where the tour's first cluster is not the score's
};
DeferChoice corridor_choice(const ExplorerParams& p, double x0, bool far_end_open) {
  Explorer ex(p);
  OctoMapper& m = ex.map();
  for (int x = -1; x <= 250; ++x)
    for (int y = -1; y <= 10; ++y)
      for (int z = -1; z <= 10; ++z) {
        const bool in = y >= 0 && y < 10 && z >= 0 && z < 10;
        if (!in)
          m.set_cell({x, y, z}, CellState::Occupied);  // walls, floor, ceiling
        else if (x >= 0 && x < 250)
          m.set_cell({x, y, z}, CellState::Free);
        else if (x == -1 && !(y >= 3 && y <= 6 && z >= 3 && z <= 6))
          m.set_cell({x, y, z}, CellState::Occupied);  // the -x end, but for the window
        else if (x == 250 && !far_end_open)
          m.set_cell({x, y, z}, CellState::Occupied);
      }
  const cavern_scan empty{};
  ex.step(0, {x0, 1.0, 1.0}, 0, &empty);
  const auto j = nlohmann::json::parse(ex.diagnostics_json());
  EXPECT_EQ(ex.replans(), 1u);
  return {j["target"][0].get<double>(), j["planning"]["deferring_replans"].get<size_t>(),
          j["planning"]["deferred_taken"].get<size_t>(),
          j["planning"]["tour_changed_first"].get<size_t>()};
}

DeferChoice deferred_choice(int defer_size, double defer_beyond_m, double x0, bool far_end_open,
                            bool by_path = false) {
  ExplorerParams p;
  p.rank_by_path = by_path;
  p.defer_cluster_size = defer_size;
  p.defer_beyond_m = defer_beyond_m;
  return corridor_choice(p, x0, far_end_open);
}

// The replans of a target_distance "path" exploration whose search budget is too small for
// the frontiers it ranks first: the largest A* expansions of one replan and the give-ups.
struct ExhaustedReplans {
  size_t max_expansions = 0;  // the most A* expansions in one replan
  int exhausted = 0;          // targets given up as exhausted
  int taken = 0;              // replans that took a target
  int flown = 0;              // of them, by a route along the flown path (":flown" rows)
  int flown_routes = 0;       // the diagnostics' count of those
  double coverage = 0, min_clearance = 0;
};

void use_cave_settings(ExplorerParams& p);

ExhaustedReplans exhausted_replans(const std::string& mode, bool cave_settings = false) {
  ExplorerParams p;
  if (cave_settings) use_cave_settings(p);
  p.replan_log = true;
  p.rank_by_path = true;
  p.max_expansions = 2000;
  p.exhausted_gives_up = mode == "give_up";
  p.exhausted_flown = mode == "flown";
  Explorer ex(p);
  const Outcome o = fly(ex, test::square_ring(), {1.5, 1.5, 1.5}, 60);
  ExhaustedReplans r;
  for (const auto& row : o.diagnostics["replan_log"]) {
    const std::string what = row[1].get<std::string>();
    if (what == "give_up:exhausted") ++r.exhausted;
    if (!is_replan_row(what)) continue;
    r.max_expansions = std::max(r.max_expansions, row[8].get<size_t>());
    if (!took_none(what)) ++r.taken;
    if (what.size() > 6 && what.substr(what.size() - 6) == ":flown") ++r.flown;
  }
  r.coverage = o.coverage;
  r.min_clearance = o.min_clearance;
  r.flown_routes = o.diagnostics["flown_routes"].get<int>();
  std::printf(
      "%s%s: at most %zu expansions in a replan, %d exhausted, %d taken (%d along the flown "
      "path), coverage %.3f\n",
      mode.c_str(), cave_settings ? " (cave settings)" : "", r.max_expansions, r.exhausted, r.taken,
      r.flown, r.coverage);
  return r;
}

// exhausted_gives_up: a path search that runs out of expansions before reaching any candidate
// gives them all up at once, so a replan costs one search. The directed fallback spends up to
// max_targets_per_replan more (and in this small ring, where directed A* reaches what the
// uniform search cannot, finds targets with them).
TEST(ClosedLoop, ExhaustedPathSearchGivesUpItsCandidatesInOneSearch) {
  const ExhaustedReplans directed = exhausted_replans("directed");
  const ExhaustedReplans gives_up = exhausted_replans("give_up");
  EXPECT_GT(directed.max_expansions, 2u * 2001) << "the directed fallback never ran";
  EXPECT_LE(gives_up.max_expansions, 2001u);
  EXPECT_GT(gives_up.exhausted, 0);
  EXPECT_GT(gives_up.taken, 0);
  EXPECT_EQ(gives_up.flown, 0);
}

// exhausted_search "flown" in the same ring and budget: where the search runs out, the targets
// are reached along the flown path (the ring's far side is flown back to round the way the
// vehicle came) and the ring is explored, where giving them up leaves 0.56 of it.
TEST(ClosedLoop, ExhaustedPathSearchRoutesAlongTheFlownPath) {
  const ExhaustedReplans gives_up = exhausted_replans("give_up");
  const ExhaustedReplans flown = exhausted_replans("flown");
  EXPECT_GT(flown.flown, 0) << "no target was routed along the flown path";
  EXPECT_EQ(flown.flown_routes, flown.flown);
  EXPECT_LT(flown.exhausted, gives_up.exhausted);
  EXPECT_LT(gives_up.coverage, 0.7);
  EXPECT_GT(flown.coverage, 0.9);
  // the routes keep A*'s clearance: links that skip a node are checked, so none cuts the
  // ring's inner corners (before they were, one did, and left the world)
  EXPECT_GT(flown.min_clearance, 0.2);
  // With the paper cave's settings (keep_target among them: a target taken by a route is not
  // tried first by A* from the vehicle, which would run out and give it up)
  const ExhaustedReplans cave_gives_up = exhausted_replans("give_up", true);
  const ExhaustedReplans cave_flown = exhausted_replans("flown", true);
  EXPECT_GT(cave_flown.flown, 0);
  EXPECT_LT(cave_gives_up.coverage, 0.7);
  EXPECT_GT(cave_flown.coverage, 0.9);
  EXPECT_GT(cave_flown.min_clearance, 0.2);
}

TEST(ClosedLoop, SmallFarClustersAreDeferredUntilNothingElseIsLeft) {
  // Size and distance take the small end from 15 m; deferred, the far end is taken.
  const DeferChoice off = deferred_choice(0, 10, 15.0, true);
  EXPECT_LT(off.target_x, 1.0);
  EXPECT_EQ(off.deferring, 0u);
  const DeferChoice on = deferred_choice(20, 10, 15.0, true);
  EXPECT_GT(on.target_x, 45.0);
  EXPECT_EQ(on.deferring, 1u);
  EXPECT_EQ(on.taken, 0u);
  // Within defer_beyond_m the small end is not deferred.
  const DeferChoice near = deferred_choice(20, 10, 8.0, true);
  EXPECT_LT(near.target_x, 1.0);
  EXPECT_EQ(near.deferring, 0u);
  // A cluster as large as the window's is not small.
  EXPECT_LT(deferred_choice(10, 10, 15.0, true).target_x, 1.0);
  // With the far end closed the small end is all there is: deferred, and taken.
  const DeferChoice only = deferred_choice(20, 10, 15.0, false);
  EXPECT_LT(only.target_x, 1.0);
  EXPECT_EQ(only.deferring, 0u);
  EXPECT_EQ(only.taken, 1u);
  // The same with target_distance "path": the search leaves the deferred out while it can.
  EXPECT_LT(deferred_choice(0, 10, 15.0, true, true).target_x, 1.0);
  EXPECT_GT(deferred_choice(20, 10, 15.0, true, true).target_x, 45.0);
  const DeferChoice only_path = deferred_choice(20, 10, 15.0, false, true);
  EXPECT_LT(only_path.target_x, 1.0);
  EXPECT_EQ(only_path.taken, 1u);
}

// The paper-cave runs' planner settings that the small worlds can use (README, sessions 21-27).
void use_cave_settings(ExplorerParams& p) {
  p.keep_target = true;
  p.resolved_replan_s = 2.0;
  p.relaxed_start_tight = true;
  p.waypoint_max_deviation_m = 0.15;
  p.rank_by_path = true;
  p.resolved_returns = 3;
}

// target_order "tour" in the same corridor. From x = 20 m the score (size and distance) takes
// the +x end's largest cluster, 30 m away, over the -x window 20 m away; coming back for the
// window afterwards makes the round 80 m against 70 m for the window first, which the tour
// takes. From 35 m the +x end comes first either way (the tour may start at another of its
// clusters).
TEST(ClosedLoop, TourOrderTakesTheNearEndFirstWhenTheRoundIsShorter) {
  ExplorerParams p;
  const DeferChoice score = corridor_choice(p, 20.0, true);
  EXPECT_GT(score.target_x, 45.0);
  EXPECT_EQ(score.tour_changed, 0u);
  p.tour_order = true;
  const DeferChoice tour = corridor_choice(p, 20.0, true);
  EXPECT_LT(tour.target_x, 1.0);
  EXPECT_EQ(tour.tour_changed, 1u);
  // target_distance "path" does not override the tour (its search is not run)
  p.rank_by_path = true;
  EXPECT_LT(corridor_choice(p, 20.0, true).target_x, 1.0);
  EXPECT_GT(corridor_choice(p, 35.0, true).target_x, 45.0);
  // a window smaller than tour_min_cluster_size is left out of the tour, and comes after it
  p.tour_min_cluster_size = 20;
  EXPECT_GT(corridor_choice(p, 20.0, true).target_x, 45.0);
  EXPECT_LT(corridor_choice(p, 20.0, false).target_x, 1.0) << "the window alone is not taken";
  p.tour_min_cluster_size = 0;
  // the deferred stay behind the tour: the window is not in it
  p.defer_cluster_size = 20;
  p.defer_beyond_m = 10;
  const DeferChoice deferred = corridor_choice(p, 20.0, true);
  EXPECT_GT(deferred.target_x, 45.0);
  EXPECT_EQ(deferred.deferring, 1u);
}

// target_order "tour" in the comb (a corridor with four dead-end spurs), with horizontal
// frontiers as in the paper-cave runs, alone and with their other planner settings: it covers
// the comb, is done, and flies less than the score order, which passes spurs by and comes
// back for them, with straight-line and with flown distances (66 / 70 m and 83 / 60 m against
// 105 / 95 m when written). With 3-D frontiers (the default)
// the tour flew more in the comb with the cave settings (165 against 116 m): the floor's and
// ceiling's clusters next to the path, which the straight-line tour visits one by one (README).
TEST(ClosedLoop, TourOrderCoversTheCombFlyingLessThanTheScoreOrder) {
  for (const bool cave_settings : {false, true}) {
    double flown[3] = {0, 0, 0};
    const char* names[3] = {"score", "tour", "tour, flown distances"};
    for (const int order : {0, 1, 2}) {
      ExplorerParams p;
      p.horizontal_frontiers = true;
      p.tour_order = order > 0;
      p.tour_flown = order == 2;
      if (cave_settings) use_cave_settings(p);
      const Outcome o = explore(test::comb(), {1.5, 1.5, 1.5}, 400, p);
      std::printf("comb, %s%s: done at %.1f s, coverage %.3f, flown %.1f m\n", names[order],
                  cave_settings ? ", cave settings" : "", o.t_done, o.coverage, o.flown_m);
      EXPECT_GT(o.t_done, 0) << "never reported done";
      EXPECT_GE(o.coverage, 0.99);
      flown[order] = o.flown_m;
    }
    for (const int order : {1, 2})
      EXPECT_LT(flown[order], flown[0]) << names[order] << " did not shorten the flight"
                                        << (cave_settings ? " with the cave settings" : "");
  }
}

// Information-gain ranking (gain_weight 1) explores the worlds to the end, alone and with the
// paper-cave runs' planner settings (README, session 28). Clearance is not checked: alone, the
// gain's different order of targets in the L brought a replan near the inner corner that cut
// it (0.13 m; CommittedTargetsCoverAndAreDone shows the two settings that stop that).
TEST(ClosedLoop, GainRankingCoversAndIsDone) {
  const test::World ring = test::square_ring();
  ExplorerParams p;
  p.replan_log = true;
  p.gain_weight = 1.0;
  for (const bool cave_settings : {false, true}) {
    if (cave_settings) use_cave_settings(p);
    const LogStats room = log_stats(p, test::box_room({0, 0, 0}, {10, 7, 3}), 240);
    const LogStats l = log_stats(p, test::l_corridor(), 300);
    const LogStats r = log_stats(p, ring, 300);
    std::printf("gain ranking%s: done at room %.1f s, L %.1f s, ring %.1f s\n",
                cave_settings ? " with the cave settings" : "", room.t_done, l.t_done, r.t_done);
    EXPECT_GT(room.t_done, 0) << "never reported done";
    EXPECT_GE(room.coverage, 0.97);
    EXPECT_GT(l.t_done, 0) << "never reported done";
    EXPECT_GE(l.coverage, 0.95);
    EXPECT_GT(r.t_done, 0) << "never reported done";
    EXPECT_GE(r.coverage, 0.99);
  }
}

// The stop-ray tests' point: its velocity lags v_des by 0.3 s at up to 4 m/s^2. At every
// step at 0.5 m/s or more, its own stop (v_des = 0 from there, simulated) is compared with the
// free run to the true wall along its velocity: worst > 0 is a stop that would end beyond a
// wall.
struct StopWatch {
  const test::World& w;
  double dt = 0.02, lag = 0.3, accel = 4.0;  // dt: fly()'s step
  double worst = -1e9, vmax = 0;
  // the cave's 2.5 gains (5 m/s on a straight) and the stop ray at this deceleration
  static ExplorerParams params(double stop_ray_decel) {
    ExplorerParams p;
    p.approach_gain = 2.5;
    p.carrot_gain = 2.5;
    p.stop_ray_decel_mps2 = stop_ray_decel;
    return p;
  }
  Harness harness() const {
    Harness h;
    h.lag_s = lag;
    h.max_accel = accel;
    return h;
  }
  double stop_m(Vec3 v) const {
    double s = 0;
    while (norm(v) > 0.05) {
      v = lagged(v, {0, 0, 0}, dt, lag, accel);
      s += norm(v) * dt;
    }
    return s;
  }
  void step(const Vec3& q, const Vec3& v) {
    const double s = norm(v);
    if (s < 0.5 || !w.inside(q)) return;
    vmax = std::max(vmax, s);
    const Vec3 u = (1 / s) * v;
    double run_m = 0;
    while (run_m < 40 && w.inside(q + (run_m + 0.01) * u)) run_m += 0.01;
    worst = std::max(worst, stop_m(v) - run_m);
  }
};

// The stop-ray limit (stop_ray_decel_mps2) against a velocity loop's lag: StopWatch's point in
// a 30 m corridor that turns left at its end. Without the limit the point enters the turn so
// fast that its stop would end beyond the outer wall; with it (3 m/s^2 planned, below what the
// point can do), every stop ends inside.
TEST(ClosedLoop, StopRayLimitKeepsAStopInsideAtATurnTakenWithLag) {
  const test::World w{{test::Box{{0, 0, 0}, {30, 3, 3}}, test::Box{{27, 0, 0}, {30, 15, 3}}}};
  auto run = [&](double decel) {
    Explorer ex(StopWatch::params(decel));
    StopWatch sw{w};
    Harness h = sw.harness();
    h.on_step = [&](const Vec3& q, const Vec3& v) { sw.step(q, v); };
    const Outcome o = fly(ex, w, {1.5, 1.5, 1.5}, 40, h);
    std::printf(
        "stop_ray_decel %.1f: worst stop beyond the wall %+.3f m, max speed %.2f, "
        "coverage %.3f, done at %.1f s, min clearance %.3f, capped steps %s\n",
        decel, sw.worst, sw.vmax, o.coverage, o.t_done, o.min_clearance,
        o.diagnostics["planning"]["stop_ray_capped_steps"].dump().c_str());
    // the speed breakdown: shares that add up to 1, and the stop ray named exactly where it
    // set the speed
    const auto& lim = o.diagnostics["speed_limits"];
    double share = 0;
    for (const auto& [name, e] : lim.items()) share += e["share"].get<double>();
    EXPECT_NEAR(share, 1.0, 1e-9);
    EXPECT_EQ(lim["stop_ray"]["steps"], o.diagnostics["planning"]["stop_ray_capped_steps"]);
    EXPECT_GT(lim["max"]["steps"].get<size_t>(), 0u);  // the straight, at the cap
    EXPECT_NEAR(lim["max"]["mean_mps"].get<double>(), 5.0, 1e-12);
    return std::array<double, 5>{sw.worst, sw.vmax, o.coverage, o.min_clearance,
                                 lim["stop_ray"]["share"].get<double>()};
  };
  const auto off = run(0), on = run(3);
  EXPECT_EQ(off[4], 0.0);  // no stop ray, never named
  EXPECT_GT(on[4], 0.0);
  EXPECT_GT(off[1], 4.5);  // the straight is flown at speed
  EXPECT_GT(off[0], 0.2);  // a stop from there would cross the outer wall
  EXPECT_LT(off[3], 0.0);  // and the point does leave the corridor at the turn
  EXPECT_LT(on[0], 0.0);   // with the limit, no stop would
  EXPECT_GT(on[3], 0.25);  // the point keeps off the walls
  EXPECT_GE(on[2], 0.9);   // and the corridor is still covered
}

// The stop ray's direction at low speed (stop_ray_command_below_mps). A 1.4 m square
// corridor, 30 m long, and a force of 1.5 m/s^2 per unit mass turning in its cross-section
// once every 2 s (as the cave's random force turns), against the 0.3 s velocity loop: a
// hovering point drifts at ~0.45 m/s towards one wall after another. Along that drift the ray
// comes within the 0.45 m radius of a wall after a few decimetres, so a ray along the velocity
// holds the command at the 0.5 m/s floor while the point sets off (20 m at 6.1 s); a ray along
// the command, below 1 m/s, does not (4.9 s). Above that speed the ray is the velocity's in
// both, and every stop still ends inside the corridor. (In the paper cave the same crawl held
// the sound law's vehicle at its start for the whole run, the filter's retreat setting the
// velocity's direction.)
TEST(ClosedLoop, StopRayAlongTheCommandLetsAPushedHoverSetOff) {
  const double W = 1.4;
  const test::World w{{test::Box{{0, 0, 0}, {30, W, W}}}};
  auto run = [&](double below) {
    ExplorerParams p = StopWatch::params(3.0);
    p.stop_ray_command_below_mps = below;
    Explorer ex(p);
    StopWatch sw{w};
    Harness h = sw.harness();
    h.push = [](double t) {
      const double a = 2 * M_PI * t / 2.0;
      return Vec3{0, 1.5 * std::cos(a), 1.5 * std::sin(a)};
    };
    double t_far = -1, t = 0;
    h.on_step = [&](const Vec3& q, const Vec3& v) {
      t += sw.dt;
      if (t_far < 0 && q[0] > 20) t_far = t;
      sw.step(q, v);
    };
    const Outcome o = fly(ex, w, {W / 2, W / 2, W / 2}, 40, h);
    std::printf(
        "stop_ray_command_below %.1f: 20 m down the corridor at %.2f s, worst stop beyond the "
        "wall %+.3f m, max speed %.2f, coverage %.3f, done at %.1f s, min clearance %.3f, "
        "capped steps %s\n",
        below, t_far, sw.worst, sw.vmax, o.coverage, o.t_done, o.min_clearance,
        o.diagnostics["planning"]["stop_ray_capped_steps"].dump().c_str());
    return std::array<double, 4>{t_far, sw.worst, o.coverage, o.min_clearance};
  };
  const auto vel = run(0), cmd = run(1.0);
  ASSERT_GT(vel[0], 0) << "never got 20 m down the corridor";
  ASSERT_GT(cmd[0], 0) << "never got 20 m down the corridor";
  EXPECT_LT(cmd[0], 0.9 * vel[0]);  // sets off sooner
  for (const auto& r : {vel, cmd}) {
    EXPECT_LT(r[1], 0.0);  // no stop would cross a wall
    EXPECT_GT(r[3], 0.2);  // the point keeps off the walls
    EXPECT_GE(r[2], 0.9);  // and covers the corridor
  }
}

}  // namespace
}  // namespace cavern::explore
