#include "planners/frontier_explorer/astar.hpp"

#include <algorithm>
#include <cmath>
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

CellState AStar::state(const GridKey& k) {
  if (!p_.memo_states) return q_.state(k);
  uint8_t& s = states_[pack(k)];
  if (s == 0) s = static_cast<uint8_t>(static_cast<uint8_t>(q_.state(k)) + 1);
  return static_cast<CellState>(s - 1);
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

int AStar::traversable(const GridKey& k, const Vec3& start, const Vec3& goal) {
  const CellState s = state(k);
  if (s == CellState::Occupied) return 0;
  const Vec3 c = q_.center(k);
  const bool near_start = dist(c, start) <= p_.start_relax_m;
  if (s == CellState::Unknown && !near_start && dist(c, goal) > p_.goal_relax_m) return 0;
  return clearance_class(k, near_start);
}

AStarResult AStar::plan(const Vec3& start, const Vec3& goal) {
  AStarResult res;
  const double r = q_.resolution();
  const GridKey ks = q_.key(start), kg = q_.key(goal);
  struct Rec {
    float g;
    uint64_t parent;
    bool closed;
  };
  std::unordered_map<uint64_t, Rec, PackedHash> rec;
  using QE = std::pair<double, uint64_t>;
  std::priority_queue<QE, std::vector<QE>, std::greater<QE>> open;
  auto h = [&](const GridKey& k) {
    return std::max(dist(q_.center(k), goal) - p_.goal_tolerance_m, 0.0);
  };
  auto is_goal = [&](const GridKey& k) {
    return k == kg || dist(q_.center(k), goal) <= p_.goal_tolerance_m;
  };
  // Cheap rejection: no traversable cell near the goal (frontiers against walls or floors)
  // would otherwise cost a search of everything reachable.
  {
    const int n = static_cast<int>(std::ceil(p_.goal_tolerance_m / r));
    bool any = false;
    for (int x = -n; x <= n && !any; ++x)
      for (int y = -n; y <= n && !any; ++y)
        for (int z = -n; z <= n && !any; ++z) {
          const GridKey k = kg + GridKey{x, y, z};
          if ((k == kg || dist(q_.center(k), goal) <= p_.goal_tolerance_m) &&
              (k == ks || traversable(k, start, goal) != 0))
            any = true;
        }
    if (!any) {
      res.goal_infeasible = true;
      return res;
    }
  }
  rec[pack(ks)] = {0.f, pack(ks), false};
  open.push({h(ks), pack(ks)});
  const auto& nb = all_neighbours();
  double step[27];
  for (size_t i = 0; i < nb.size(); ++i)
    step[i] =
        r *
        std::sqrt(static_cast<double>(nb[i].x * nb[i].x + nb[i].y * nb[i].y + nb[i].z * nb[i].z));
  uint64_t found = 0;
  bool ok = false;
  while (!open.empty()) {
    auto [f, pk] = open.top();
    open.pop();
    Rec& cur = rec[pk];
    if (cur.closed) continue;
    cur.closed = true;
    const GridKey k = unpack(pk);
    if (is_goal(k)) {
      ok = true;
      found = pk;
      break;
    }
    if (++res.expansions > p_.max_expansions) {
      res.exhausted = true;
      break;
    }
    const double g = cur.g;
    for (size_t i = 0; i < nb.size(); ++i) {
      const GridKey n = k + nb[i];
      const uint64_t pn = pack(n);
      auto it = rec.find(pn);
      const double ng = g + step[i];
      if (it != rec.end() && (it->second.closed || it->second.g <= ng)) continue;
      const int cls = traversable(n, start, goal);
      if (cls == 0) continue;
      const double cost = cls == 2 ? ng : g + p_.tight_cost * step[i];
      if (cls == 1 && it != rec.end() && it->second.g <= cost) continue;
      rec[pn] = {static_cast<float>(cost), pk, false};
      open.push({cost + h(n), pn});
    }
  }
  if (!ok) return res;
  res.found = true;
  for (uint64_t p = found;; p = rec[p].parent) {
    res.cells.push_back(unpack(p));
    if (p == pack(ks)) break;
  }
  std::reverse(res.cells.begin(), res.cells.end());
  res.path.push_back(start);
  for (size_t i = 1; i < res.cells.size(); ++i) res.path.push_back(q_.center(res.cells[i]));
  if (res.cells.size() == 1) res.path.push_back(q_.center(res.cells[0]));
  for (size_t i = 1; i < res.path.size(); ++i) res.length_m += dist(res.path[i - 1], res.path[i]);
  return res;
}

}  // namespace cavern::explore
