#include "planners/frontier_explorer/tour.hpp"

#include <algorithm>
#include <limits>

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

}  // namespace

std::vector<size_t> open_tour(const Vec3& start, const std::vector<Vec3>& pts) {
  const size_t n = pts.size();
  if (n == 0) return {};
  Tour t;
  t.d.assign(n + 1, std::vector<double>(n + 1, 0.0));
  auto node = [&](size_t i) -> const Vec3& { return i == 0 ? start : pts[i - 1]; };
  for (size_t i = 0; i <= n; ++i)
    for (size_t j = 0; j <= n; ++j) t.d[i][j] = dist(node(i), node(j));
  // nearest neighbour from the start
  std::vector<bool> used(n + 1, false);
  used[0] = true;
  t.p.push_back(0);
  for (size_t s = 0; s < n; ++s) {
    size_t best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (size_t j = 1; j <= n; ++j)
      if (!used[j] && t.d[t.p.back()][j] < bd) {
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
