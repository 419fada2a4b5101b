#include "planners/frontier_explorer/astar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

namespace cavern::explore {

double cell_distance(const OccupancyQuery& q, const Vec3& p, const GridKey& k) {
  const Vec3 c = q.center(k);
  const double h = 0.5 * q.resolution();
  double s = 0;
  for (int a = 0; a < 3; ++a) {
    double d = std::max(std::fabs(p[a] - c[a]) - h, 0.0);
    s += d * d;
  }
  return std::sqrt(s);
}

namespace {
// Distance from the centre of cell 0 to the cube of cell (x, y, z).
double offset_distance(const GridKey& k, double res) {
  double s = 0;
  for (int v : {k.x, k.y, k.z}) {
    double d = std::max(std::abs(v) * res - 0.5 * res, 0.0);
    s += d * d;
  }
  return std::sqrt(s);
}

// Cells whose cube comes closer than r to the centre of cell 0, nearest cube first (the first
// occupied cell found is the nearest one), with their cube distances.
std::vector<std::pair<double, GridKey>> make_ball(double r, double res) {
  std::vector<std::pair<double, GridKey>> b;
  const int n = static_cast<int>(std::ceil(r / res + 0.5));
  for (int x = -n; x <= n; ++x)
    for (int y = -n; y <= n; ++y)
      for (int z = -n; z <= n; ++z) {
        const double d = offset_distance({x, y, z}, res);
        if (d < r) b.push_back({d, {x, y, z}});
      }
  std::stable_sort(b.begin(), b.end(),
                   [](const auto& a, const auto& c) { return a.first < c.first; });
  return b;
}

std::vector<GridKey> keys(const std::vector<std::pair<double, GridKey>>& b) {
  std::vector<GridKey> k;
  k.reserve(b.size());
  for (const auto& e : b) k.push_back(e.second);
  return k;
}
}  // namespace

AStar::AStar(const OccupancyQuery& q, const AStarParams& p)
    : q_(q),
      p_(p),
      tight_(p.tight_clearance_m > 0 && p.tight_clearance_m < p.clearance_m),
      ball_relaxed_(keys(make_ball(std::min(p.start_clearance_m, p.clearance_m), q.resolution()))) {
  p_.tight_cost = std::max(1.0, p_.tight_cost);
  const auto b = make_ball(p.clearance_m, q.resolution());
  ball_ = keys(b);
  ball_dist_.reserve(b.size());
  for (const auto& e : b) ball_dist_.push_back(e.first);
}

uint8_t AStar::state_bits(const GridKey& k) {
  const uint64_t pk = pack(k);
  auto read = [&] {
    const bool no_go = p_.no_go && !p_.no_go->empty() && p_.no_go->count(pk) != 0;
    return static_cast<uint8_t>(static_cast<uint8_t>(q_.state(k)) | (no_go ? 4 : 0));
  };
  if (!p_.memo_states) return read();
  uint8_t& s = states_[pk];
  if (s == 0) s = static_cast<uint8_t>(read() + 8);  // bit 3: read
  return static_cast<uint8_t>(s & 7);
}

int AStar::clearance_class(const GridKey& k, bool relaxed) {
  uint8_t& c = cache_[pack(k)];
  const int shift = relaxed ? 2 : 0;
  if ((c >> shift) & 3) return ((c >> shift) & 3) - 1;
  int cls = 2;
  if (relaxed) {
    for (const auto& d : ball_relaxed_)
      if (state(k + d) == CellState::Occupied) {
        cls = 0;
        break;
      }
  } else {
    for (size_t i = 0; i < ball_.size(); ++i)
      if (state(k + ball_[i]) == CellState::Occupied) {
        cls = tight_ && ball_dist_[i] >= p_.tight_clearance_m ? 1 : 0;
        break;
      }
  }
  c = static_cast<uint8_t>(c | ((cls + 1) << shift));
  return cls;
}

bool AStar::segment_clear(const Vec3& a, const Vec3& b) {
  const double len = dist(a, b);
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.25 * q_.resolution()))));
  GridKey last{};
  for (int i = 0; i <= n; ++i) {
    const GridKey k = q_.key(a + (static_cast<double>(i) / n) * (b - a));
    if (i > 0 && k == last) continue;
    last = k;
    const uint8_t bits = state_bits(k);
    if (static_cast<CellState>(bits & 3) != CellState::Free || (bits & 4)) return false;
    if (clearance_class(k) != 2) return false;
  }
  return true;
}

std::vector<Vec3> shortcut_path(AStar& astar, const std::vector<Vec3>& path, double max_run_m,
                                double step) {
  std::vector<Vec3> out;
  if (path.empty()) return out;
  out.push_back(path[0]);
  size_t i = 0;
  while (i + 1 < path.size()) {
    size_t j = i + 1;  // one step of the path is always taken
    double run = dist(path[i], path[j]);
    while (j + 1 < path.size()) {
      const double next = run + dist(path[j], path[j + 1]);
      if (next > max_run_m || !astar.segment_clear(path[i], path[j + 1])) break;
      run = next;
      ++j;
    }
    const double len = dist(path[i], path[j]);
    const int n = std::max(1, static_cast<int>(std::floor(len / step)));
    for (int s = 1; s < n; ++s)
      out.push_back(path[i] + (static_cast<double>(s) / n) * (path[j] - path[i]));
    out.push_back(path[j]);
    i = j;
  }
  return out;
}

int AStar::traversable(const GridKey& k, const Vec3& start, const std::vector<Vec3>& goals) {
  const uint8_t bits = state_bits(k);
  const CellState s = static_cast<CellState>(bits & 3);
  if (s == CellState::Occupied || (bits & 4)) return 0;
  const Vec3 c = q_.center(k);
  const bool near_start = dist(c, start) <= p_.start_relax_m;
  if (s == CellState::Unknown && !near_start &&
      std::none_of(goals.begin(), goals.end(),
                   [&](const Vec3& g) { return dist(c, g) <= p_.goal_relax_m; }))
    return 0;
  if (!near_start || !p_.relaxed_start_tight) return clearance_class(k, near_start);
  // Near the start the relaxed clearance makes a cell traversable, but at the tight cost
  // unless it has the full clearance: the path leaves a vehicle pushed close to a wall, and
  // does not cut the corners within start_relax_m of every replan.
  const int full = clearance_class(k, false);
  if (full != 0) return full;
  return clearance_class(k, true) == 2 ? 1 : 0;
}

bool AStar::goal_feasible(const Vec3& start, const Vec3& goal, const std::vector<Vec3>& goals) {
  // Cheap rejection: no traversable cell near the goal (frontiers against walls or floors)
  // would otherwise cost a search of everything reachable.
  const double r = q_.resolution();
  const GridKey ks = q_.key(start), kg = q_.key(goal);
  const int n = static_cast<int>(std::ceil(p_.goal_tolerance_m / r));
  for (int x = -n; x <= n; ++x)
    for (int y = -n; y <= n; ++y)
      for (int z = -n; z <= n; ++z) {
        const GridKey k = kg + GridKey{x, y, z};
        if ((k == kg || dist(q_.center(k), goal) <= p_.goal_tolerance_m) &&
            (k == ks || traversable(k, start, goals) != 0))
          return true;
      }
  return false;
}

struct AStar::Tree {
  struct Rec {
    float g;
    uint64_t parent;
    bool closed;
  };
  std::unordered_map<uint64_t, Rec, PackedHash> rec;
};

uint64_t AStar::search(const Vec3& start, const std::vector<Vec3>& goals,
                       const std::function<double(const GridKey&)>& h,
                       const std::function<bool(const GridKey&, double)>& visit, Tree& tree,
                       AStarResult& stats, bool* stopped) {
  const double r = q_.resolution();
  const GridKey ks = q_.key(start);
  auto& rec = tree.rec;
  using QE = std::pair<double, uint64_t>;
  std::priority_queue<QE, std::vector<QE>, std::greater<QE>> open;
  rec[pack(ks)] = {0.f, pack(ks), false};
  open.push({h(ks), pack(ks)});
  const auto& nb = all_neighbours();
  double step[27];
  for (size_t i = 0; i < nb.size(); ++i)
    step[i] =
        r *
        std::sqrt(static_cast<double>(nb[i].x * nb[i].x + nb[i].y * nb[i].y + nb[i].z * nb[i].z));
  *stopped = false;
  while (!open.empty()) {
    auto [f, pk] = open.top();
    open.pop();
    Tree::Rec& cur = rec[pk];
    if (cur.closed) continue;
    cur.closed = true;
    const GridKey k = unpack(pk);
    const double g = cur.g;
    if (visit(k, g)) {
      *stopped = true;
      return pk;
    }
    if (++stats.expansions > p_.max_expansions) {
      stats.exhausted = true;
      break;
    }
    for (size_t i = 0; i < nb.size(); ++i) {
      const GridKey n = k + nb[i];
      const uint64_t pn = pack(n);
      auto it = rec.find(pn);
      const double ng = g + step[i];
      if (it != rec.end() && (it->second.closed || it->second.g <= ng)) continue;
      const int cls = traversable(n, start, goals);
      if (cls == 0) continue;
      const double cost = cls == 2 ? ng : g + p_.tight_cost * step[i];
      if (cls == 1 && it != rec.end() && it->second.g <= cost) continue;
      rec[pn] = {static_cast<float>(cost), pk, false};
      open.push({cost + h(n), pn});
    }
  }
  return 0;
}

void AStar::extract(const Tree& tree, uint64_t to, const Vec3& start, AStarResult& res) const {
  const uint64_t ps = pack(q_.key(start));
  res.found = true;
  for (uint64_t p = to;; p = tree.rec.at(p).parent) {
    res.cells.push_back(unpack(p));
    if (p == ps) break;
  }
  std::reverse(res.cells.begin(), res.cells.end());
  res.path.push_back(start);
  for (size_t i = 1; i < res.cells.size(); ++i) res.path.push_back(q_.center(res.cells[i]));
  if (res.cells.size() == 1) res.path.push_back(q_.center(res.cells[0]));
  for (size_t i = 1; i < res.path.size(); ++i) res.length_m += dist(res.path[i - 1], res.path[i]);
}

AStarResult AStar::plan(const Vec3& start, const Vec3& goal) {
  AStarResult res;
  const std::vector<Vec3> goals{goal};
  if (!goal_feasible(start, goal, goals)) {
    res.goal_infeasible = true;
    return res;
  }
  const GridKey kg = q_.key(goal);
  auto h = [&](const GridKey& k) {
    return std::max(dist(q_.center(k), goal) - p_.goal_tolerance_m, 0.0);
  };
  auto is_goal = [&](const GridKey& k, double) {
    return k == kg || dist(q_.center(k), goal) <= p_.goal_tolerance_m;
  };
  Tree tree;
  bool stopped = false;
  const uint64_t found = search(start, goals, h, is_goal, tree, res, &stopped);
  if (stopped) extract(tree, found, start, res);
  return res;
}

BestTargetResult AStar::plan_best(const Vec3& start, const std::vector<Vec3>& goals,
                                  const std::vector<double>& prize, double weight) {
  BestTargetResult out;
  const size_t n = goals.size();
  out.cost.assign(n, std::numeric_limits<double>::infinity());
  out.infeasible.assign(n, false);
  std::vector<GridKey> kg(n);
  size_t left = 0;
  for (size_t i = 0; i < n; ++i) {
    kg[i] = q_.key(goals[i]);
    out.infeasible[i] = !goal_feasible(start, goals[i], goals);
    if (!out.infeasible[i]) ++left;
  }
  if (left == 0) return out;
  double best_score = -std::numeric_limits<double>::infinity();
  uint64_t best_cell = 0;
  // the highest prize among the feasible goals not reached yet (changes only when one is)
  auto top_unreached = [&] {
    double m = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i)
      if (!out.infeasible[i] && !(out.cost[i] < std::numeric_limits<double>::infinity()))
        m = std::max(m, prize[i]);
    return m;
  };
  double top = top_unreached();
  auto visit = [&](const GridKey& k, double g) {
    bool reached_now = false;
    const Vec3 c = q_.center(k);
    for (size_t i = 0; i < n; ++i) {
      if (out.infeasible[i] || out.cost[i] < std::numeric_limits<double>::infinity()) continue;
      if (!(k == kg[i] || dist(c, goals[i]) <= p_.goal_tolerance_m)) continue;
      out.cost[i] = g;
      --left;
      reached_now = true;
      const double score = prize[i] - weight * g;
      if (score > best_score) {
        best_score = score;
        out.best = static_cast<int>(i);
        best_cell = pack(k);
      }
    }
    if (left == 0) return true;
    if (reached_now) top = top_unreached();
    // costs only grow from here: a goal not reached yet scores at most its prize - weight * g
    return out.best >= 0 && best_score >= top - weight * g;
  };
  Tree tree;
  bool stopped = false;
  search(
      start, goals, [](const GridKey&) { return 0.0; }, visit, tree, out.path, &stopped);
  out.complete = !stopped && !out.path.exhausted;
  if (out.best >= 0) extract(tree, best_cell, start, out.path);
  return out;
}

}  // namespace cavern::explore
