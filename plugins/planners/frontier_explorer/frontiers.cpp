#include "planners/frontier_explorer/frontiers.hpp"

#include <algorithm>
#include <deque>
#include <limits>

namespace cavern::explore {

bool Frontiers::is_frontier(const OccupancyQuery& q, const GridKey& k, bool horizontal_only) {
  if (q.state(k) != CellState::Free) return false;
  const auto& n = face_neighbours();  // the first 4 are the horizontal ones
  const size_t count = horizontal_only ? 4 : n.size();
  for (size_t i = 0; i < count; ++i)
    if (q.state(k + n[i]) == CellState::Unknown) return true;
  return false;
}

void Frontiers::update(const OccupancyQuery& q, const std::vector<GridKey>& changed) {
  std::unordered_set<uint64_t, PackedHash> seen;
  seen.reserve(changed.size() * 4);
  auto check = [&](const GridKey& k) {
    const uint64_t p = pack(k);
    if (!seen.insert(p).second) return;
    if (is_frontier(q, k, horizontal_only_))
      cells_.insert(p);
    else
      cells_.erase(p);
  };
  for (const auto& k : changed) {
    check(k);
    for (const auto& d : face_neighbours()) check(k + d);
  }
}

std::vector<GridKey> Frontiers::cells() const {
  std::vector<uint64_t> v(cells_.begin(), cells_.end());
  std::sort(v.begin(), v.end());
  std::vector<GridKey> out;
  out.reserve(v.size());
  for (uint64_t p : v) out.push_back(unpack(p));
  return out;
}

std::vector<Cluster> Frontiers::clusters(
    const OccupancyQuery& q, const ClusterParams& p,
    const std::unordered_set<uint64_t, PackedHash>* exclude) const {
  std::vector<Cluster> out;
  // excluded cells count as assigned: they neither seed nor join a cluster
  std::unordered_set<uint64_t, PackedHash> assigned;
  assigned.reserve(cells_.size() * 2);
  if (exclude)
    for (uint64_t k : *exclude)
      if (cells_.count(k)) assigned.insert(k);
  const double r = q.resolution();
  const double lim2 = (p.radius_m / r) * (p.radius_m / r);
  for (const GridKey& seed : cells()) {
    if (assigned.count(pack(seed))) continue;
    Cluster c;
    std::deque<GridKey> open{seed};
    assigned.insert(pack(seed));
    while (!open.empty()) {
      GridKey k = open.front();
      open.pop_front();
      c.members.push_back(k);
      for (const auto& d : all_neighbours()) {
        GridKey n = k + d;
        const uint64_t pn = pack(n);
        if (!cells_.count(pn) || assigned.count(pn)) continue;
        const double dx = n.x - seed.x, dy = n.y - seed.y, dz = n.z - seed.z;
        if (dx * dx + dy * dy + dz * dz > lim2) continue;
        assigned.insert(pn);
        open.push_back(n);
      }
    }
    if (static_cast<int>(c.members.size()) < p.min_size) continue;
    Vec3 sum{0, 0, 0};
    for (const auto& m : c.members) sum = sum + q.center(m);
    c.size = c.members.size();
    c.centroid = (1.0 / static_cast<double>(c.size)) * sum;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& m : c.members) {
      double dd = dist(q.center(m), c.centroid);
      if (dd < best) {
        best = dd;
        c.target = m;
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace cavern::explore
