#include "core/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "core/json_io.hpp"

namespace cavern {

CoverageTracker::CoverageTracker(std::vector<double> free_centres)
    : free_(std::move(free_centres)),
      t_known_(free_.size() / 3, std::numeric_limits<double>::quiet_NaN()) {
  free_.resize(3 * t_known_.size());
  pending_ = free_;
  pending_idx_.resize(t_known_.size());
  for (size_t i = 0; i < pending_idx_.size(); ++i) pending_idx_[i] = static_cast<uint32_t>(i);
}

bool CoverageTracker::update(double now, const Known& known) {
  const size_t n = pending_idx_.size();
  if (n == 0) return true;
  flags_.assign(n, 0);
  if (!known(pending_.data(), n, flags_.data())) return false;
  size_t w = 0;
  for (size_t i = 0; i < n; ++i) {
    if (flags_[i]) {
      t_known_[pending_idx_[i]] = now;
      continue;
    }
    for (int a = 0; a < 3; ++a) pending_[3 * w + a] = pending_[3 * i + a];
    pending_idx_[w++] = pending_idx_[i];
  }
  pending_.resize(3 * w);
  pending_idx_.resize(w);
  return true;
}

double CoverageTracker::coverage() const {
  if (t_known_.empty()) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - static_cast<double>(pending_idx_.size()) / static_cast<double>(t_known_.size());
}

void CoverageTracker::write_map(std::ostream& out) const {
  struct Column {
    size_t free = 0, known = 0;
    double first = std::numeric_limits<double>::infinity(), last = -1;
  };
  // Voxels of one column have bit-identical centre x and y (origin + size * (i + 0.5)).
  std::map<std::pair<double, double>, Column> cols;
  for (size_t i = 0; i < t_known_.size(); ++i) {
    Column& c = cols[{free_[3 * i], free_[3 * i + 1]}];
    ++c.free;
    if (std::isnan(t_known_[i])) continue;
    ++c.known;
    c.first = std::min(c.first, t_known_[i]);
    c.last = std::max(c.last, t_known_[i]);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out << "x,y,free,known,t_first,t_all\n";
  for (const auto& [xy, c] : cols)
    out << format_double(xy.first) << ',' << format_double(xy.second) << ',' << c.free << ','
        << c.known << ',' << format_double(c.known ? c.first : nan) << ','
        << format_double(c.known == c.free ? c.last : nan) << '\n';
}

}  // namespace cavern
