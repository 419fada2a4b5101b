#include "planners/frontier_explorer/explorer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "planners/frontier_explorer/tour.hpp"

namespace cavern::explore {

const char* to_string(ReplanReason r) {
  switch (r) {
    case ReplanReason::None:
      return "none";
    case ReplanReason::Initial:
      return "initial";
    case ReplanReason::NearEnd:
      return "near_end";
    case ReplanReason::Stale:
      return "stale";
    case ReplanReason::Blocked:
      return "blocked";
    case ReplanReason::Retry:
      return "retry";
    case ReplanReason::Stalled:
      return "stalled";
    case ReplanReason::AfterResolved:
      return "after_resolved";
  }
  return "?";
}

ReplanReason replan_reason(bool has_path, double t, double path_t0, double remaining_m,
                           bool blocked, const ExplorerParams& p) {
  if (!has_path) return ReplanReason::Initial;
  if (blocked) return ReplanReason::Blocked;
  if (remaining_m < p.replan_near_end_m) return ReplanReason::NearEnd;
  if (t - path_t0 > p.replan_period_s) return ReplanReason::Stale;
  return ReplanReason::None;
}

bool path_blocked(const OccupancyQuery& q, const std::vector<SplineSample>& samples, size_t from,
                  const std::vector<GridKey>& occupied, double clearance) {
  if (from >= samples.size() || occupied.empty()) return false;
  Vec3 lo = samples[from].p, hi = samples[from].p;
  for (size_t i = from; i < samples.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], samples[i].p[a]);
      hi[a] = std::max(hi[a], samples[i].p[a]);
    }
  const double pad = clearance + q.resolution();
  for (const GridKey& k : occupied) {
    const Vec3 c = q.center(k);
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && c[a] >= lo[a] - pad && c[a] <= hi[a] + pad;
    if (!inside) continue;
    for (size_t i = from; i < samples.size(); ++i)
      if (cell_distance(q, samples[i].p, k) < clearance) return true;
  }
  return false;
}

Explorer::Explorer(const ExplorerParams& p)
    : p_(p), map_(std::make_unique<OctoMapper>(p.map)), frontiers_(p.horizontal_frontiers) {}
Explorer::~Explorer() = default;

namespace {
// the give-up reasons' names (Explorer's kGoalInfeasible ... kReturned), in the diagnostics
constexpr const char* kGiveUpNames[] = {"goal_infeasible", "no_path", "exhausted", "unresolved",
                                        "stalled",         "stuck",   "returned"};
// A failed search that died next to the start says nothing about the target: the vehicle is
// boxed in (e.g. pushed against a wall).
bool boxed_in(const AStarResult& r) { return !r.goal_infeasible && r.expansions < 30; }
}  // namespace

void Explorer::give_up(const Vec3& target, int why) {
  blacklist_.push_back({target, why});
  ++blacklist_why_[why];
  if (p_.replan_log) log_.push_back({now_, std::string("give_up:") + kGiveUpNames[why], target, 0});
}

int Explorer::failure_reason(const AStarResult& r) {
  return r.goal_infeasible ? kGoalInfeasible : r.exhausted ? kExhausted : kNoPath;
}

bool Explorer::blacklisted(const Vec3& c) const {
  for (const auto& b : blacklist_)
    if (dist(b.at, c) <= p_.blacklist_radius_m) return true;
  return false;
}

namespace {

// The cells along from + s dir for s = s0, s0 + half a cell, ... up to range_m, each visited
// once per run of samples that fall in it (a run in the cell packed as `skip` is not visited
// at the start); visit(key, packed key, s) returns true to stop there. Returns that s, or a
// negative value when the march ends without stopping.
template <class Visit>
double march(const OccupancyQuery& q, const Vec3& from, const Vec3& dir, double s0, double range_m,
             uint64_t skip, Visit&& visit) {
  const double step = 0.5 * q.resolution();
  uint64_t last = skip;
  for (double s = s0; s <= range_m; s += step) {
    const GridKey k = q.key(from + s * dir);
    const uint64_t pk = pack(k);
    if (pk == last) continue;
    last = pk;
    if (visit(k, pk, s)) return s;
  }
  return -1;
}

}  // namespace

size_t view_gain(const OccupancyQuery& q, const Vec3& from, double range_m) {
  constexpr int kAzimuths = 32;
  constexpr double kElevationsDeg[] = {-10.0, 0.0, 10.0};
  const double step = 0.5 * q.resolution();
  std::vector<uint64_t> seen;
  for (const double el_deg : kElevationsDeg) {
    const double el = el_deg * M_PI / 180.0;
    for (int a = 0; a < kAzimuths; ++a) {
      const double az = 2.0 * M_PI * a / kAzimuths;
      const Vec3 d{std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
      march(q, from, d, step, range_m, ~0ull, [&](const GridKey& k, uint64_t pk, double) {
        const CellState st = q.state(k);
        if (st == CellState::Unknown) seen.push_back(pk);
        return st == CellState::Occupied;
      });
    }
  }
  std::sort(seen.begin(), seen.end());
  return static_cast<size_t>(std::unique(seen.begin(), seen.end()) - seen.begin());
}

double free_run(const OccupancyQuery& q, const Vec3& from, const Vec3& dir, double range_m) {
  const double step = 0.5 * q.resolution();
  // the start cell is not looked at
  const double s =
      march(q, from, dir, step, range_m, pack(q.key(from)),
            [&](const GridKey& k, uint64_t, double) { return q.state(k) != CellState::Free; });
  return s < 0 ? range_m : s - step;  // the last sample in free space
}

double tube_run(const OccupancyQuery& q, const Vec3& from, const Vec3& dir, double radius_m,
                int rays, double range_m) {
  // an orthonormal pair across dir, from whichever axis is least along it
  const Vec3 axis = std::abs(dir[2]) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
  Vec3 a = cross(dir, axis);
  a = (1.0 / norm(a)) * a;
  const Vec3 b = cross(dir, a);
  const double step = 0.5 * q.resolution();
  double run = range_m;
  for (int i = 0; i < 2 * rays; ++i) {
    // the outer ring at radius_m, the inner one at half of it, turned by half a ray's angle
    const bool inner = i >= rays;
    const double phi = 2.0 * M_PI * ((i % rays) + (inner ? 0.5 : 0.0)) / rays;
    const Vec3 start =
        from + (inner ? 0.5 : 1.0) * radius_m * (std::cos(phi) * a + std::sin(phi) * b);
    bool entered = false;
    const double s = march(q, start, dir, 0.0, run, ~0ull, [&](const GridKey& k, uint64_t, double) {
      if (q.state(k) == CellState::Free) {
        entered = true;
        return false;
      }
      return entered;
    });
    if (s >= 0) run = std::max(0.0, s - step);  // the last sample in free space
  }
  return run;
}

double cloud_run(const cavern_obstacles& cloud, const Vec3& from, const Vec3& dir, double radius_m,
                 double range_m, double min_step_m) {
  if (cloud.count == 0 || !cloud.nearest) return range_m;
  auto clearance = [&](double s) {
    const Vec3 q = from + s * dir;
    return cloud.nearest(cloud.ctx, q.data(), nullptr);
  };
  // a vehicle already within radius_m may go on as long as it comes no closer
  const double limit = std::min(radius_m, clearance(0) - kCloudRunTolerance);
  // sphere tracing: no point of the ray within c - limit of a sample at clearance c is blocked,
  // so `safe` (the last sample plus that) is a lower bound on the first blocked point
  double s = 0, safe = 0;
  while (s < range_m) {
    const double c = clearance(s);
    if (c < limit) return std::min(safe, range_m);
    safe = s + (c - limit);
    s += std::max(c - limit, min_step_m);
  }
  return range_m;
}

double stop_speed_cap(double distance_m, double decel_mps2, double lag_s) {
  if (distance_m <= 0) return 0;
  // the positive root of v^2 / (2 a) + lag v - d = 0
  return decel_mps2 * (std::sqrt(lag_s * lag_s + 2.0 * distance_m / decel_mps2) - lag_s);
}

bool Explorer::replan(double t, const Vec3& pos, bool keep) {
  const double c0 = thread_cpu_s();
  const size_t e0 = astar_expansions_;
  double cluster_s = 0;
  ++replans_;
  last_attempt_t_ = t;
  // Clusters depend on the frontier set only, which changes with a scan: replans between two
  // scans (e.g. near_end firing again on a short path) reuse them.
  if (clusters_stale_) {
    clusters_ = frontiers_.clusters(*map_, ClusterParams{p_.cluster_radius_m, p_.min_cluster_size},
                                    dead_.empty() ? nullptr : &dead_);
    clusters_stale_ = false;
    cluster_s = thread_cpu_s() - c0;
  }
  AStarParams ap;
  ap.clearance_m = p_.collision_radius_m + p_.clearance_margin_m;
  if (p_.tight_clearance_margin_m > 0)
    ap.tight_clearance_m = p_.collision_radius_m + p_.tight_clearance_margin_m;
  ap.tight_cost = p_.tight_cost;
  ap.start_clearance_m = p_.collision_radius_m + 0.25 * p_.clearance_margin_m;
  ap.start_relax_m = 1.0;
  ap.relaxed_start_tight = p_.relaxed_start_tight;
  ap.goal_tolerance_m = p_.goal_tolerance_m;
  ap.goal_relax_m = p_.goal_tolerance_m + 0.2;
  ap.max_expansions = static_cast<size_t>(p_.max_expansions);
  const std::unordered_set<uint64_t> no_go = no_go_cells(pos);
  ap.no_go = &no_go;
  AStar astar(*map_, ap);
  bool ok = false, trapped = false;
  // no_go_sealed_cells: a search from the vehicle that reached no target after expanding all
  // it could, fewer cells than that, with no-go balls in the way: they seal it in (trapped)
  bool sealed = false;
  auto seals = [&](size_t expansions, bool complete) {
    if (p_.no_go_sealed_cells <= 0 || no_go.empty() || !complete ||
        expansions >= static_cast<size_t>(p_.no_go_sealed_cells))
      return false;
    sealed = trapped = true;
    return true;
  };
  auto searched_all = [](const AStarResult& r) { return !r.goal_infeasible && !r.exhausted; };
  int tries = 0;
  size_t failed = 0;
  // gain_weight: the view gain of each cluster that got one this replan (-1: none), for the log
  std::vector<double> gains(clusters_.size(), -1.0);
  auto take = [&](const AStarResult& r, const Cluster& c) {
    const auto ci = static_cast<size_t>(&c - clusters_.data());
    target_gain_ = ci < gains.size() ? gains[ci] : -1.0;
    path_ = r.path;
    std::vector<Vec3> pulled;
    if (p_.shortcut_run_m > 0)
      pulled = shortcut_path(astar, path_, p_.shortcut_run_m, map_->resolution());
    tracker_.reset(catmull_rom(
        thin_path(p_.shortcut_run_m > 0 ? pulled : path_, p_.waypoint_spacing_m,
                  p_.waypoint_max_deviation_m > 0 ? p_.waypoint_max_deviation_m
                                                  : std::numeric_limits<double>::infinity()),
        p_.spline_ds_m));
    target_ = map_->center(c.target);
    if (p_.unresolved_gives_up_cluster) target_members_ = c.members;
    target_resolved_ = false;
    target_routed_ = false;
    target_size_ = c.size;
    path_t0_ = t;
    ok = true;
  };
  const std::vector<Cluster>& cl = clusters_;
  // keep_target: the cluster that holds the target now, tried first; a target A* cannot reach
  // is given up as below (so the ranking leaves it out)
  // (exhausted_flown: not a target taken by a route along the flown path, which A* from here
  // would not reach either; one whose A* runs out is not given up, the ranking routes again)
  bool kept = false;
  if (keep && !target_routed_ && frontiers_.contains(map_->key(target_)) && !blacklisted(target_)) {
    const GridKey tk = map_->key(target_);
    for (const Cluster& c : cl)
      if (std::find(c.members.begin(), c.members.end(), tk) != c.members.end()) {
        const Vec3 goal = map_->center(c.target);
        if (blacklisted(goal)) break;
        const AStarResult r = astar.plan(pos, goal);
        ++astar_calls_;
        astar_expansions_ += r.expansions;
        if (r.found) {
          take(r, c);
          kept = true;
          ++kept_targets_;
        } else if (!boxed_in(r) && !seals(r.expansions, searched_all(r)) &&
                   !(r.exhausted && p_.exhausted_flown)) {
          give_up(goal, failure_reason(r));
        }
        break;
      }
  }
  std::vector<std::pair<double, size_t>> ranked;
  std::vector<double> prize(cl.size(), 0.0);  // the score without the distance
  for (size_t i = 0; i < cl.size(); ++i) {
    const Vec3 c = map_->center(cl[i].target);
    if (blacklisted(c)) continue;
    prize[i] = p_.size_weight * std::log1p(static_cast<double>(cl[i].size));
    ranked.push_back({p_.distance_weight * dist(c, pos) - prize[i], i});
  }
  std::sort(ranked.begin(), ranked.end());
  if (p_.gain_weight > 0) {
    // the gain_candidates best get their view's gain and are ranked again, ahead of the rest
    const size_t n = std::min(ranked.size(), static_cast<size_t>(p_.gain_candidates));
    for (size_t j = 0; j < n; ++j) {
      const size_t i = ranked[j].second;
      gains[i] = static_cast<double>(view_gain(*map_, map_->center(cl[i].target), p_.gain_range_m));
      const double g = p_.gain_weight * std::log1p(gains[i]);
      ++gain_evals_;
      prize[i] += g;
      ranked[j].first -= g;
    }
    std::sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(n));
  }
  // defer_cluster_size: small clusters far away behind the rest, in their order; `first` are
  // the others
  size_t first = ranked.size();
  if (p_.defer_cluster_size > 0) {
    const auto it = std::stable_partition(ranked.begin(), ranked.end(), [&](const auto& r) {
      const Cluster& c = cl[r.second];
      return !(c.size < static_cast<size_t>(p_.defer_cluster_size) &&
               dist(map_->center(c.target), pos) > p_.defer_beyond_m);
    });
    first = static_cast<size_t>(it - ranked.begin());
    if (first > 0 && first < ranked.size()) ++deferring_replans_;
  }
  // tour_order: the best-ranked clusters (not deferred, of at least tour_min_cluster_size
  // cells, at most tour_candidates) in the order of an open tour from the vehicle through
  // their targets, then the others not deferred in rank order; tried in turn by directed A*
  if (p_.tour_order && first > 0) {
    std::vector<std::pair<double, size_t>> tour, rest;
    for (size_t j = 0; j < first; ++j)
      (tour.size() < static_cast<size_t>(p_.tour_candidates) &&
               cl[ranked[j].second].size >= static_cast<size_t>(p_.tour_min_cluster_size)
           ? tour
           : rest)
          .push_back(ranked[j]);
    std::vector<Vec3> pts;
    for (const auto& r : tour) pts.push_back(map_->center(cl[r.second].target));
    const std::vector<size_t> order =
        p_.tour_flown ? open_tour(flown_distances(flown_, pos, pts)) : open_tour(pos, pts);
    std::vector<std::pair<double, size_t>> head;
    for (const size_t o : order) head.push_back(tour[o]);
    head.insert(head.end(), rest.begin(), rest.end());
    if (head.front().second != ranked.front().second) ++tour_changed_first_;
    std::copy(head.begin(), head.end(), ranked.begin());
  }
  const bool by_path = p_.rank_by_path && !p_.tour_order;
  const size_t searched = first > 0 ? first : ranked.size();  // the "path" search's pool
  // With rank_by_path, a search that ran out of expansions before reaching any of the
  // candidates falls back to A* towards them in rank order (directed, it reaches farther).
  bool directed = !by_path && !ok;
  if (by_path && !ranked.empty() && !ok) {
    std::vector<Vec3> goals;
    std::vector<double> prizes;
    for (size_t j = 0; j < searched && j < static_cast<size_t>(p_.path_candidates); ++j) {
      goals.push_back(map_->center(cl[ranked[j].second].target));
      prizes.push_back(prize[ranked[j].second]);
    }
    const BestTargetResult b = astar.plan_best(pos, goals, prizes, p_.distance_weight);
    ++astar_calls_;
    astar_expansions_ += b.path.expansions;
    const bool any_feasible = std::count(b.infeasible.begin(), b.infeasible.end(), false) > 0;
    if (b.best >= 0) {
      take(b.path, cl[ranked[b.best].second]);
      if (static_cast<size_t>(b.best) >= first) ++deferred_taken_;
    } else if (any_feasible && b.complete && b.path.expansions < 30) {
      trapped = true;  // as below: boxed in, the targets say nothing
    } else if (b.best < 0 && any_feasible) {
      seals(b.path.expansions, b.complete);
    }
    directed = b.best < 0 && !b.complete && !trapped;
    // exhausted_gives_up / exhausted_flown: the search ran out of expansions before reaching
    // any goal
    const bool exhausted = directed && (p_.exhausted_gives_up || p_.exhausted_flown);
    if (exhausted) directed = false;
    // exhausted_flown: the goals by their score along the flown path, each by the graph's
    // route and A* from its end; tried[j] = 1 + the failure of goal j's A* from there
    std::vector<int> tried(goals.size(), 0);
    if (exhausted && p_.exhausted_flown && flown_.size() > 1) {
      const size_t from = flown_.nearest(pos);
      std::vector<size_t> pred;
      const std::vector<double> gd = flown_.distances_from(from, &pred, [&](size_t i, size_t j) {
        return astar.segment_clear(flown_.node(i), flown_.node(j));
      });
      std::vector<size_t> at(goals.size());
      std::vector<std::pair<double, size_t>> order;
      for (size_t j = 0; j < goals.size(); ++j) {
        if (b.infeasible[j]) continue;
        at[j] = flown_.nearest(goals[j]);
        const double d =
            dist(pos, flown_.node(from)) + gd[at[j]] + dist(flown_.node(at[j]), goals[j]);
        if (std::isfinite(d)) order.push_back({p_.distance_weight * d - prizes[j], j});
      }
      std::sort(order.begin(), order.end());
      for (const auto& [score, j] : order) {
        if (tries++ >= p_.max_targets_per_replan) break;
        const AStarResult leg = astar.plan(flown_.node(at[j]), goals[j]);
        ++astar_calls_;
        astar_expansions_ += leg.expansions;
        if (!leg.found) {
          tried[j] = 1 + failure_reason(leg);
          continue;
        }
        AStarResult r = leg;
        r.path = {pos};
        for (const size_t n : FlownGraph::route(pred, at[j])) r.path.push_back(flown_.node(n));
        r.path.insert(r.path.end(), leg.path.begin() + 1, leg.path.end());
        take(r, cl[ranked[j].second]);
        if (j >= first) ++deferred_taken_;
        ++flown_routes_;
        target_routed_ = true;
        break;
      }
    }
    // goals given up: near no traversable cell, unreachable (every reachable cell was
    // searched), or beyond the expansions (exhausted_gives_up)
    if (!trapped)
      for (size_t j = 0; j < goals.size(); ++j) {
        const bool reached = b.cost[j] < std::numeric_limits<double>::infinity();
        if (b.infeasible[j])
          give_up(goals[j], kGoalInfeasible);
        else if (b.complete && !reached)
          give_up(goals[j], kNoPath);
        else if (exhausted && !(p_.exhausted_flown && flown_.size() > 1))
          give_up(goals[j], kExhausted);
        else if (tried[j] > 0)
          give_up(goals[j], tried[j] - 1);
        else
          continue;
        ++failed;
      }
  }
  for (size_t k = 0; k < ranked.size(); ++k) {
    if (!directed) break;
    const size_t i = ranked[k].second;
    const Vec3 goal = map_->center(cl[i].target);
    if (by_path && blacklisted(goal)) continue;  // given up by the search above
    if (tries++ >= p_.max_targets_per_replan) break;
    AStarResult r = astar.plan(pos, goal);
    ++astar_calls_;
    astar_expansions_ += r.expansions;
    if (!r.found) {
      // boxed in: keep the target and do not count towards done
      if (boxed_in(r) || seals(r.expansions, searched_all(r))) {
        trapped = true;
        break;
      }
      give_up(goal, failure_reason(r));
      ++failed;
      continue;
    }
    take(r, cl[i]);
    if (k >= first) ++deferred_taken_;
    break;
  }
  last_clusters_.clear();
  for (size_t k = 0; k < ranked.size() && k < 20; ++k) {
    const Cluster& c = cl[ranked[k].second];
    last_clusters_.push_back({c.centroid, c.size, c.target, {}});
  }
  if (sealed) {
    no_go_.clear();
    ++no_go_sealed_;
  }
  if (ok) {
    failures_ = 0;
  } else {
    path_.clear();
    tracker_.reset({});
    // Done only when every cluster has been tried and given up: clusters left untried (more
    // than max_targets_per_replan failed) are tried at the next retry.
    const bool none_left = !trapped && failed == ranked.size();
    if (!none_left)
      failures_ = 0;
    else if (tally_.scans >= static_cast<size_t>(p_.min_scans_before_done) &&
             ++failures_ >= p_.done_after_failures) {
      if (no_go_cleared_ < p_.no_go_clears && !no_go_.empty())
        clear_no_go();
      else
        done_ = true;
    }
  }
  const double dt = thread_cpu_s() - c0;
  if (p_.replan_log)
    log_.push_back({t,
                    ok       ? (kept ? ":kept" : (target_routed_ ? ":flown" : ""))
                    : sealed ? ":sealed"
                             : ":none",
                    ok ? target_ : pos, ok ? target_size_ : 0, 1e3 * dt, 1e3 * cluster_s,
                    astar_expansions_ - e0, ok ? target_gain_ : -1.0});
  plan_cpu_s_ += dt;
  plan_cpu_max_s_ = std::max(plan_cpu_max_s_, dt);
  return ok;
}

bool Explorer::stalled(double t) {
  if (p_.stall_s <= 0 || tracker_.empty()) return false;
  const double left = tracker_.remaining_m();
  // A new target (beyond the blacklist radius of the watched one) or progress restarts the
  // clock; a replan to the same target keeps it, so replanning does not hide a stall.
  if (!stall_watching_ || dist(target_, stall_target_) > p_.blacklist_radius_m ||
      left < stall_best_m_ - p_.stall_progress_m) {
    stall_watching_ = true;
    stall_target_ = target_;
    stall_best_m_ = left;
    stall_t0_ = t;
    return false;
  }
  return t - stall_t0_ > p_.stall_s;
}

bool Explorer::stuck(double t, const Vec3& pos) {
  if (p_.stuck_s <= 0 || tracker_.empty()) {
    stuck_watching_ = false;
    return false;
  }
  if (!stuck_watching_ || dist(pos, stuck_anchor_) > p_.stuck_radius_m) {
    stuck_watching_ = true;
    stuck_anchor_ = pos;
    stuck_t0_ = t;
    return false;
  }
  if (t - stuck_t0_ <= p_.stuck_s) return false;
  // balls along the spline ahead, the first one just clear of the vehicle's closest sample
  const auto& s = tracker_.samples();
  const double r = p_.no_go_radius_m;
  const double s0 = tracker_.closest_s();
  double next = s0 + r + 0.2;
  for (size_t i = tracker_.closest_index(); i < s.size() && next <= s0 + p_.no_go_length_m + r;
       ++i)
    if (s[i].s >= next) {
      no_go_.push_back(s[i].p);
      next += r;
    }
  stuck_watching_ = false;
  return true;
}

void Explorer::clear_no_go() {
  no_go_.clear();
  ++no_go_cleared_;
  failures_ = 0;
  std::erase_if(blacklist_,
                [](const GivenUp& g) { return g.why != kUnresolved && g.why != kReturned; });
}

void Explorer::note_resolved(const Vec3& target) {
  auto spot = std::find_if(
      resolved_spots_.begin(), resolved_spots_.end(),
      [&](const ResolvedSpot& s) { return dist(s.at, target) <= p_.blacklist_radius_m; });
  if (spot == resolved_spots_.end()) spot = resolved_spots_.insert(spot, {target, 0});
  if (++spot->n == p_.resolved_returns) give_up(spot->at, kReturned);
}

std::unordered_set<uint64_t> Explorer::no_go_cells(const Vec3& pos) const {
  std::unordered_set<uint64_t> cells;
  const double r = p_.no_go_radius_m;
  const double res = map_->resolution();
  const int n = static_cast<int>(std::ceil(r / res));
  for (const Vec3& c : no_go_) {
    if (dist(pos, c) <= r) continue;
    const GridKey kc = map_->key(c);
    for (int x = -n; x <= n; ++x)
      for (int y = -n; y <= n; ++y)
        for (int z = -n; z <= n; ++z) {
          const GridKey k = kc + GridKey{x, y, z};
          if (dist(map_->center(k), c) <= r) cells.insert(pack(k));
        }
  }
  return cells;
}

Command Explorer::step(double t, const Vec3& pos, double yaw, const cavern_scan* scan,
                       const Vec3& vel, const cavern_obstacles* cloud) {
  Command cmd;
  if (has_path_ && target_resolved_) resolved_flight_s_ += t - now_;
  now_ = t;
  if ((p_.tour_order && p_.tour_flown) || p_.exhausted_flown) flown_.add(pos);
  if (scan) {
    const InsertStats st = map_->insert(*scan);
    const double c0 = thread_cpu_s();
    std::vector<GridKey> occ;
    std::vector<GridKey> changed = map_->take_changed(&occ);
    frontiers_.update(*map_, changed);
    clusters_stale_ = true;
    if (has_path_ && !target_resolved_ && !frontiers_.contains(map_->key(target_))) {
      target_resolved_ = true;
      if (p_.replan_log) log_.push_back({t, "resolved", target_, 0});
      if (p_.resolved_returns > 0) note_resolved(target_);
    }
    if (has_path_ && path_blocked(*map_, tracker_.samples(), tracker_.closest_index(), occ,
                                  p_.collision_radius_m + 0.5 * path_margin()))
      blocked_ = true;
    const double c1 = thread_cpu_s();
    frontier_cpu_s_ += c1 - c0;
    tally_.add(st, c1 - c0);
  }
  if (done_) {
    cmd.done = true;
    return cmd;
  }
  ReplanReason why = ReplanReason::None;
  bool held = false;  // the stuck watchdog fired (it replans as a stall does)
  if (!has_path_) {
    stuck_watching_ = false;
    if (tally_.scans > 0 && t - last_attempt_t_ >= p_.retry_s)
      why = replans_ == 0 ? ReplanReason::Initial : ReplanReason::Retry;
  } else {
    if (!tracker_.empty()) tracker_.update(pos, p_.carrot_distance_m, 6.0, p_.carrot_max_chord_m);
    why = replan_reason(true, t, path_t0_, tracker_.remaining_m(), blocked_, p_);
    if (why == ReplanReason::None && stalled(t)) why = ReplanReason::Stalled;
    if (why == ReplanReason::None && stuck(t, pos)) {
      why = ReplanReason::Stalled;
      held = true;
    }
    if (why == ReplanReason::None && p_.resolved_replan_s > 0 && target_resolved_ &&
        t - path_t0_ >= p_.resolved_replan_s)
      why = ReplanReason::AfterResolved;
  }
  if (why != ReplanReason::None) {
    if (why == ReplanReason::NearEnd && frontiers_.contains(map_->key(target_))) {
      give_up(target_, kUnresolved);  // got there and it is still a frontier
      if (p_.unresolved_gives_up_cluster) {
        for (const GridKey& k : target_members_) dead_.insert(pack(k));
        clusters_stale_ = true;
      }
    }
    if (why == ReplanReason::Stalled) {
      give_up(target_, held ? kStuck : kStalled);
      stall_watching_ = false;
    }
    ++reason_count_[static_cast<int>(why)];
    blocked_ = false;
    has_path_ = replan(
        t, pos, p_.keep_target && (why == ReplanReason::Stale || why == ReplanReason::Blocked));
    if (p_.replan_log) log_.back().what.insert(0, to_string(why));
  }
  if (done_) {
    cmd.done = true;
    return cmd;
  }
  if (!has_path_ || tracker_.empty()) {  // hover while waiting for a path
    speed_limits_.add(SpeedLimit::NoPath, 0.0);
    return cmd;
  }
  // the tracker was updated at pos above unless a replan has just reset it
  const Vec3 carrot = why != ReplanReason::None
                          ? tracker_.update(pos, p_.carrot_distance_m, 6.0, p_.carrot_max_chord_m)
                          : tracker_.carrot();
  const Vec3 d = carrot - pos;
  const double dn = norm(d);
  if (dn > 1e-3) {
    const double left = tracker_.remaining_m();
    double speed = p_.max_speed_mps;
    SpeedLimit bind = SpeedLimit::Max;
    const auto limit = [&](double cap, SpeedLimit cause) {
      if (cap < speed) {
        speed = cap;
        bind = cause;
      }
    };
    limit(std::max(p_.min_speed_mps, p_.approach_gain * left), SpeedLimit::Approach);
    limit(p_.carrot_gain * dn + p_.min_speed_mps, SpeedLimit::Carrot);
    if (p_.max_lateral_accel_mps2 > 0) {
      // look as far ahead as a stop from the speed cap takes, plus the carrot distance
      const double horizon = p_.max_speed_mps * p_.max_speed_mps / (2 * p_.max_decel_mps2) +
                             p_.carrot_distance_m;
      limit(std::max(p_.min_speed_mps, tracker_.bend_speed_limit(p_.max_lateral_accel_mps2,
                                                                 p_.max_decel_mps2, horizon)),
            SpeedLimit::Bend);
    }
    const double vn = norm(vel);
    const bool along_velocity = vn > 1e-3 && vn >= p_.stop_ray_command_below_mps;
    if (p_.stop_ray_decel_mps2 > 0 && (along_velocity || p_.stop_ray_command_below_mps > 0)) {
      // look as far as a stop from the speed cap takes, plus the buffer
      const double a = p_.stop_ray_decel_mps2, lag = p_.stop_ray_lag_s;
      const double r = p_.stop_ray_radius_m;
      const double range = p_.max_speed_mps * (lag + p_.max_speed_mps / (2 * a)) +
                           p_.stop_ray_buffer_m + r + map_->resolution();
      const Vec3 u = along_velocity ? (1.0 / vn) * vel : (1.0 / dn) * d;
      double run = free_run(*map_, pos, u, range) - r;
      if (p_.stop_ray_tube_rays > 0)
        run = std::min(run, tube_run(*map_, pos, u, r, p_.stop_ray_tube_rays, range));
      if (cloud && r > 0) run = std::min(run, cloud_run(*cloud, pos, u, r, range));
      if (run < range - r) {
        const double cap =
            std::max(p_.min_speed_mps, stop_speed_cap(run - p_.stop_ray_buffer_m, a, lag));
        limit(cap, SpeedLimit::StopRay);  // the last limit: it names every step it caps
      }
    }
    speed_limits_.add(bind, speed);
    for (int a = 0; a < 3; ++a) cmd.v[a] = speed * d[a] / dn;
  }
  if (p_.yaw_to_heading && std::hypot(cmd.v[0], cmd.v[1]) > 0.3) {
    const double err = std::remainder(std::atan2(cmd.v[1], cmd.v[0]) - yaw, 2 * M_PI);
    cmd.v[3] = std::clamp(p_.yaw_gain * err, -p_.max_yaw_rate, p_.max_yaw_rate);
  }
  return cmd;
}

void SpeedLimitTally::diagnostics(nlohmann::json& j) const {
  static const char* const names[kSpeedLimits] = {"max",  "approach", "carrot",
                                                  "bend", "stop_ray", "no_path"};
  size_t total = 0;
  for (size_t n : steps) total += n;
  nlohmann::json out = nlohmann::json::object();
  for (int k = 0; k < kSpeedLimits; ++k) {
    const double n = static_cast<double>(steps[k]);
    out[names[k]] = {{"steps", steps[k]},
                     {"share", total > 0 ? n / static_cast<double>(total) : 0.0},
                     {"mean_mps", steps[k] > 0 ? speed_sum[k] / n : 0.0}};
  }
  j["speed_limits"] = std::move(out);
}

std::string Explorer::diagnostics_json() const {
  using nlohmann::json;
  auto v3 = [](const Vec3& v) { return json::array({v[0], v[1], v[2]}); };
  json path = json::array();
  const size_t pstep = std::max<size_t>(1, path_.size() / 100);
  for (size_t i = 0; i < path_.size(); i += pstep) path.push_back(v3(path_[i]));
  json spl = json::array();
  const auto& s = tracker_.samples();
  const size_t sstep = std::max<size_t>(1, s.size() / 100);
  for (size_t i = 0; i < s.size(); i += sstep) spl.push_back(v3(s[i].p));
  json clusters = json::array();
  for (const auto& c : last_clusters_) clusters.push_back({{"c", v3(c.centroid)}, {"n", c.size}});
  json reasons = json::object();
  for (int r = 1; r < kReplanReasons; ++r) reasons[to_string(static_cast<ReplanReason>(r))] = reason_count_[r];
  const double nr = static_cast<double>(std::max<size_t>(replans_, 1));
  json j{{"done", done_},
         {"path", path},
         {"spline", spl},
         {"carrot", v3(tracker_.carrot())},
         {"target", v3(target_)},
         {"clusters", clusters},
         {"frontiers", frontiers_.size()},
         {"blacklisted", blacklist_.size()},
         {"no_go_balls", no_go_.size()},
         {"dead_frontier_cells", dead_.size()},
         {"no_go_cleared", no_go_cleared_},
         {"no_go_sealed", no_go_sealed_},
         {"replans", replans_},
         {"kept_targets", kept_targets_},
         {"flown_routes", flown_routes_},
         {"resolved_flight_s", resolved_flight_s_},
         {"replan_reasons", reasons},
         {"planning",
          {{"cpu_s", plan_cpu_s_},
           {"ms_per_replan", 1e3 * plan_cpu_s_ / nr},
           {"max_ms_per_replan", 1e3 * plan_cpu_max_s_},
           {"astar_calls", astar_calls_},
           {"astar_expansions", astar_expansions_},
           {"gain_evals", gain_evals_},
           {"stop_ray_capped_steps", speed_limits_.steps[static_cast<int>(SpeedLimit::StopRay)]},
           {"deferring_replans", deferring_replans_},
           {"deferred_taken", deferred_taken_},
           {"tour_changed_first", tour_changed_first_}}}};
  json why = json::object();
  for (int k = 0; k < kGiveUpReasons; ++k) why[kGiveUpNames[k]] = blacklist_why_[k];
  j["blacklist_reasons"] = std::move(why);
  if (p_.replan_log) {
    json log = json::array();
    for (const LogEntry& l : log_)
      log.push_back({l.t, l.what, l.at[0], l.at[1], l.at[2], l.n, l.cpu_ms, l.cluster_ms,
                     l.expansions, l.gain});
    j["replan_log"] = std::move(log);
  }
  speed_limits_.diagnostics(j);
  tally_.diagnostics(*map_, j);
  j["mapping"]["frontier_cpu_s"] = frontier_cpu_s_;
  return j.dump();
}

}  // namespace cavern::explore
