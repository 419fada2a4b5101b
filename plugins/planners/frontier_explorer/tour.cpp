#include "planners/frontier_explorer/tour.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

namespace cavern::explore {
namespace {

// A move must shorten the tour by more than this (m): no cycling on rounding.
constexpr double kEps = 1e-9;

// Node 0 is the start, node i + 1 is pts[i]; the path is p[0] = 0, p[1..n].
struct Tour {
  std::vector<std::vector<double>> d;
  std::vector<size_t> p;

  double edge(size_t a, size_t b) const { return d[a][b]; }

  // 2-opt: reverse p[i..j]; first improving move, true if one was made
  bool two_opt() {
    const size_t n = p.size() - 1;
    for (size_t i = 1; i < n; ++i)
      for (size_t j = i + 1; j <= n; ++j) {
        double delta = edge(p[i - 1], p[j]) - edge(p[i - 1], p[i]);
        if (j < n) delta += edge(p[i], p[j + 1]) - edge(p[j], p[j + 1]);
        if (delta < -kEps) {
          std::reverse(p.begin() + static_cast<std::ptrdiff_t>(i),
                       p.begin() + static_cast<std::ptrdiff_t>(j) + 1);
          return true;
        }
      }
    return false;
  }

  // or-opt: move p[i..i+len-1] between two other consecutive nodes (or to the end), either
  // way round; first improving move
  bool or_opt() {
    const size_t n = p.size() - 1;
    for (size_t len = 1; len <= 3; ++len)
      for (size_t i = 1; i + len - 1 <= n; ++i) {
        const size_t a = p[i], b = p[i + len - 1], prev = p[i - 1];
        const bool has_next = i + len <= n;
        const size_t next = has_next ? p[i + len] : 0;
        const double removed = edge(prev, a) + (has_next ? edge(b, next) - edge(prev, next) : 0);
        std::vector<size_t> rest(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(i));
        rest.insert(rest.end(), p.begin() + static_cast<std::ptrdiff_t>(i + len), p.end());
        for (size_t k = 0; k < rest.size(); ++k) {
          const bool has_after = k + 1 < rest.size();
          for (const bool reversed : {false, true}) {
            if (k == i - 1 && !reversed) continue;  // where it is now
            const size_t first = reversed ? b : a, last = reversed ? a : b;
            double added = edge(rest[k], first);
            if (has_after) added += edge(last, rest[k + 1]) - edge(rest[k], rest[k + 1]);
            if (added - removed < -kEps) {
              std::vector<size_t> seg(p.begin() + static_cast<std::ptrdiff_t>(i),
                                      p.begin() + static_cast<std::ptrdiff_t>(i + len));
              if (reversed) std::reverse(seg.begin(), seg.end());
              rest.insert(rest.begin() + static_cast<std::ptrdiff_t>(k) + 1, seg.begin(),
                          seg.end());
              p = std::move(rest);
              return true;
            }
          }
        }
      }
    return false;
  }
};

// The straight-line matrix over start (node 0) and pts (nodes 1..n).
std::vector<std::vector<double>> straight_distances(const Vec3& start,
                                                    const std::vector<Vec3>& pts) {
  const size_t n = pts.size();
  std::vector<std::vector<double>> d(n + 1, std::vector<double>(n + 1, 0.0));
  auto node = [&](size_t i) -> const Vec3& { return i == 0 ? start : pts[i - 1]; };
  for (size_t i = 0; i <= n; ++i)
    for (size_t j = 0; j <= n; ++j) d[i][j] = dist(node(i), node(j));
  return d;
}

}  // namespace

std::vector<size_t> open_tour(const Vec3& start, const std::vector<Vec3>& pts) {
  return open_tour(straight_distances(start, pts));
}

std::vector<size_t> open_tour(const std::vector<std::vector<double>>& d) {
  if (d.size() < 2) return {};
  const size_t n = d.size() - 1;
  Tour t;
  t.d = d;
  // nearest neighbour from the start
  std::vector<bool> used(n + 1, false);
  used[0] = true;
  t.p.push_back(0);
  for (size_t s = 0; s < n; ++s) {
    size_t best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (size_t j = 1; j <= n; ++j)
      if (!used[j] && (best == 0 || t.d[t.p.back()][j] < bd)) {
        bd = t.d[t.p.back()][j];
        best = j;
      }
    used[best] = true;
    t.p.push_back(best);
  }
  // every accepted move shortens the tour by more than kEps, so this ends; the cap only bounds
  // the time on pathological inputs
  for (int pass = 0; pass < 10000; ++pass)
    if (!t.two_opt() && !t.or_opt()) break;
  std::vector<size_t> order;
  order.reserve(n);
  for (size_t k = 1; k <= n; ++k) order.push_back(t.p[k] - 1);
  return order;
}

FlownGraph::FlownGraph(double spacing_m, double link_m) : spacing_m_(spacing_m), link_m_(link_m) {}

uint64_t FlownGraph::cell(const Vec3& p, int dx, int dy, int dz) const {
  auto c = [&](double v, int o) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(v / link_m_)) + o + (1 << 20)) &
           0x1fffff;
  };
  return c(p[0], dx) << 42 | c(p[1], dy) << 21 | c(p[2], dz);
}

void FlownGraph::add(const Vec3& p) {
  if (!nodes_.empty() && dist(p, nodes_.back()) < spacing_m_) return;
  const size_t i = nodes_.size();
  nodes_.push_back(p);
  links_.emplace_back();
  auto link = [&](size_t j) {
    const double l = dist(nodes_[i], nodes_[j]);
    links_[i].push_back({j, l});
    links_[j].push_back({i, l});
  };
  if (i > 0) link(i - 1);
  std::vector<size_t> near;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const auto it = cells_.find(cell(p, dx, dy, dz));
        if (it == cells_.end()) continue;
        for (const size_t j : it->second)
          if (j + 1 != i && dist(p, nodes_[j]) <= link_m_) near.push_back(j);
      }
  std::sort(near.begin(), near.end());
  for (const size_t j : near) link(j);
  cells_[cell(p)].push_back(i);
}

size_t FlownGraph::nearest(const Vec3& p) const {
  size_t best = 0;
  double bd = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < nodes_.size(); ++i)
    if (dist(p, nodes_[i]) < bd) {
      bd = dist(p, nodes_[i]);
      best = i;
    }
  return best;
}

std::vector<double> FlownGraph::distances_from(
    size_t from, std::vector<size_t>* pred,
    const std::function<bool(size_t, size_t)>& usable) const {
  std::vector<double> d(nodes_.size(), std::numeric_limits<double>::infinity());
  if (pred) pred->assign(nodes_.size(), nodes_.size());
  using QE = std::pair<double, size_t>;
  std::priority_queue<QE, std::vector<QE>, std::greater<QE>> open;
  d[from] = 0;
  if (pred) (*pred)[from] = from;
  open.push({0.0, from});
  while (!open.empty()) {
    const auto [g, i] = open.top();
    open.pop();
    if (g > d[i]) continue;
    for (const auto& [j, l] : links_[i]) {
      if (!(g + l < d[j])) continue;
      if (usable && j + 1 != i && i + 1 != j && !usable(i, j)) continue;
      d[j] = g + l;
      if (pred) (*pred)[j] = i;
      open.push({d[j], j});
    }
  }
  return d;
}

std::vector<size_t> FlownGraph::route(const std::vector<size_t>& pred, size_t to) {
  std::vector<size_t> r;
  if (to >= pred.size() || pred[to] >= pred.size()) return r;
  for (size_t i = to;; i = pred[i]) {
    r.push_back(i);
    if (pred[i] == i) break;
  }
  std::reverse(r.begin(), r.end());
  return r;
}

std::vector<std::vector<double>> flown_distances(const FlownGraph& g, const Vec3& start,
                                                 const std::vector<Vec3>& pts) {
  if (g.size() == 0) return straight_distances(start, pts);
  const size_t n = pts.size();
  std::vector<std::vector<double>> d(n + 1, std::vector<double>(n + 1, 0.0));
  auto point = [&](size_t i) -> const Vec3& { return i == 0 ? start : pts[i - 1]; };
  std::vector<size_t> at(n + 1);
  std::vector<double> off(n + 1);
  for (size_t i = 0; i <= n; ++i) {
    at[i] = g.nearest(point(i));
    off[i] = dist(point(i), g.node(at[i]));
  }
  std::unordered_map<size_t, std::vector<double>> from;  // one Dijkstra per distinct node
  for (size_t i = 0; i <= n; ++i)
    if (!from.count(at[i])) from.emplace(at[i], g.distances_from(at[i]));
  for (size_t i = 0; i <= n; ++i)
    for (size_t j = 0; j <= n; ++j)
      if (i != j) d[i][j] = off[i] + from.at(at[i])[at[j]] + off[j];
  return d;
}

double open_tour_length(const Vec3& start, const std::vector<Vec3>& pts,
                        const std::vector<size_t>& order) {
  double len = 0;
  Vec3 at = start;
  for (const size_t i : order) {
    len += dist(at, pts[i]);
    at = pts[i];
  }
  return len;
}

}  // namespace cavern::explore
