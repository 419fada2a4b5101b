#include "planners/frontier_explorer/spline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cavern::explore {

namespace {
// distance from p to the segment a-b
double segment_distance(const Vec3& a, const Vec3& b, const Vec3& p) {
  const Vec3 ab = b - a;
  const double l2 = dot(ab, ab);
  const double w = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return dist(a + w * ab, p);
}
}  // namespace

std::vector<Vec3> thin_path(const std::vector<Vec3>& path, double spacing, double max_deviation) {
  std::vector<Vec3> out;
  if (path.empty()) return out;
  std::vector<size_t> kept{0};  // indices in path of the points kept
  // would the segment from path[a] to path[b] stray beyond max_deviation from the points
  // between them?
  auto strays = [&](size_t a, size_t b) {
    for (size_t j = a + 1; j < b; ++j)
      if (segment_distance(path[a], path[b], path[j]) > max_deviation + 1e-9) return true;
    return false;
  };
  double acc = 0;
  for (size_t i = 1; i + 1 < path.size(); ++i) {
    acc += dist(path[i - 1], path[i]);
    if (acc >= spacing || strays(kept.back(), i + 1)) {
      kept.push_back(i);
      acc = 0;
    }
  }
  if (path.size() > 1) {
    // drop a kept point too close to the end so the last segment is not tiny, unless the
    // segment without it would stray
    const size_t last = path.size() - 1;
    if (kept.size() > 1 && dist(path[kept.back()], path[last]) < 0.5 * spacing &&
        !strays(kept[kept.size() - 2], last))
      kept.pop_back();
    kept.push_back(last);
  }
  for (size_t i : kept) out.push_back(path[i]);
  return out;
}

std::vector<SplineSample> catmull_rom(const std::vector<Vec3>& in, double ds) {
  std::vector<SplineSample> out;
  std::vector<Vec3> pts;
  for (const auto& p : in)
    if (pts.empty() || dist(pts.back(), p) > 1e-9) pts.push_back(p);
  if (pts.empty()) return out;
  if (pts.size() == 1) {
    out.push_back({pts[0], 0.0});
    return out;
  }
  const size_t n = pts.size();
  std::vector<Vec3> P;
  P.reserve(n + 2);
  P.push_back(2.0 * pts[0] - pts[1]);
  for (const auto& p : pts) P.push_back(p);
  P.push_back(2.0 * pts[n - 1] - pts[n - 2]);
  auto knot = [](const Vec3& a, const Vec3& b) { return std::sqrt(std::max(dist(a, b), 1e-9)); };
  auto lerp = [](const Vec3& a, const Vec3& b, double ta, double tb, double t) {
    const double w = (t - ta) / (tb - ta);
    return (1 - w) * a + w * b;
  };
  out.push_back({pts[0], 0.0});
  for (size_t i = 1; i + 2 < P.size(); ++i) {
    const Vec3 &p0 = P[i - 1], &p1 = P[i], &p2 = P[i + 1], &p3 = P[i + 2];
    const double t0 = 0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
    const int steps = std::max(1, static_cast<int>(std::ceil(dist(p1, p2) / ds)));
    for (int s = 1; s <= steps; ++s) {
      const double t = t1 + (t2 - t1) * s / steps;
      const Vec3 a1 = lerp(p0, p1, t0, t1, t), a2 = lerp(p1, p2, t1, t2, t),
                 a3 = lerp(p2, p3, t2, t3, t);
      const Vec3 b1 = lerp(a1, a2, t0, t2, t), b2 = lerp(a2, a3, t1, t3, t);
      const Vec3 c = s == steps ? p2 : lerp(b1, b2, t1, t2, t);
      out.push_back({c, out.back().s + dist(out.back().p, c)});
    }
  }
  return out;
}

void CarrotTracker::reset(std::vector<SplineSample> samples) {
  samples_ = std::move(samples);
  idx_ = 0;
  carrot_ = samples_.empty() ? Vec3{} : samples_.front().p;
}

double CarrotTracker::bend_speed_limit(double max_lateral_accel, double max_decel,
                                       double horizon_m, double chord_m) const {
  double v2 = std::numeric_limits<double>::infinity();
  if (samples_.size() < 3) return v2;
  const double s0 = samples_[idx_].s;
  // samples about chord_m behind and ahead of j; a starts at the last sample at least
  // chord_m behind the closest one (or the first sample)
  size_t a = static_cast<size_t>(
      std::upper_bound(samples_.begin(), samples_.begin() + static_cast<long>(idx_), s0 - chord_m,
                       [](double s, const SplineSample& q) { return s < q.s; }) -
      samples_.begin());
  a = a > 0 ? a - 1 : 0;
  size_t b = idx_;
  for (size_t j = idx_; j < samples_.size() && samples_[j].s <= s0 + horizon_m; ++j) {
    const double sj = samples_[j].s;
    while (a + 1 < j && samples_[a + 1].s <= sj - chord_m) ++a;
    if (b < j) b = j;
    while (b + 1 < samples_.size() && samples_[b].s < sj + chord_m) ++b;
    if (a == j || b == j) continue;
    const Vec3 u = samples_[a].p - samples_[j].p, w = samples_[b].p - samples_[j].p;
    const double la = norm(u), lb = norm(w), lc = dist(samples_[a].p, samples_[b].p);
    if (la <= 0 || lb <= 0 || lc <= 0) continue;
    const double kappa = 2.0 * norm(cross(u, w)) / (la * lb * lc);  // 4 area / (abc)
    if (kappa <= 1e-9) continue;
    v2 = std::min(v2, max_lateral_accel / kappa + 2.0 * max_decel * (sj - s0));
  }
  return std::sqrt(v2);
}

Vec3 CarrotTracker::update(const Vec3& pos, double lookahead_m, double window_m,
                           double max_chord_m) {
  if (samples_.empty()) return pos;
  const double s_max = samples_[idx_].s + window_m;
  double best = std::numeric_limits<double>::infinity();
  size_t bi = idx_;
  for (size_t i = idx_; i < samples_.size() && samples_[i].s <= s_max; ++i) {
    const double d = dist(samples_[i].p, pos);
    if (d < best) {
      best = d;
      bi = i;
    }
  }
  idx_ = bi;
  const double target = samples_[idx_].s + lookahead_m;
  size_t j = idx_;
  while (j + 1 < samples_.size() && samples_[j + 1].s <= target) ++j;
  if (j + 1 < samples_.size() && samples_[j].s < target) {
    const double w = (target - samples_[j].s) / (samples_[j + 1].s - samples_[j].s);
    carrot_ = (1 - w) * samples_[j].p + w * samples_[j + 1].p;
  } else {
    carrot_ = samples_[j].p;
  }
  if (max_chord_m > 0) {
    // Walk back from the carrot until the chord pos -> carrot hugs the skipped samples: within
    // max_chord_m, plus (for a vehicle further off than that) the excess of its offset from
    // the closest sample, the excess fading linearly in arc length to 0 at the candidate.
    // A straight chord from an offset position back to a straight spline meets it exactly,
    // and a vehicle following the chords never gets further off than it is (an allowance of
    // the whole offset would let it drift outwards by max_chord_m per update). Without the
    // allowance a vehicle pushed more than max_chord_m off the spline (by a filter or a gust)
    // gets the closest sample as its carrot on a straight stretch too, and the speed law
    // (explorer.cpp) crawls until it is back on the line.
    const double s0 = samples_[idx_].s, excess = std::max(0.0, best - max_chord_m);
    for (size_t c = j;; --c) {
      const Vec3 cand = c == j ? carrot_ : samples_[c].p;
      const double len = (c == j ? target : samples_[c].s) - s0;
      bool ok = true;
      for (size_t i = idx_; i <= c && ok; ++i) {
        const double fade = len > 0 ? std::max(0.0, 1.0 - (samples_[i].s - s0) / len) : 0.0;
        ok = segment_distance(pos, cand, samples_[i].p) <= max_chord_m + 1e-9 + fade * excess;
      }
      if (ok || c == idx_) {
        carrot_ = cand;
        break;
      }
    }
  }
  return carrot_;
}

}  // namespace cavern::explore
