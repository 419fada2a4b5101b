// Path smoothing (a centripetal Catmull-Rom spline through thinned A* waypoints), its
// discretisation, and the carrot tracker of the paper (§IV-D): the closest spline sample to
// the vehicle is searched over the discretised spline, never behind the previous one, and the
// carrot is the sample carrot_distance ahead of it along the spline.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_SPLINE_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_SPLINE_HPP

#include <limits>
#include <vector>

#include "planners/frontier_explorer/grid.hpp"

namespace cavern::explore {

struct SplineSample {
  Vec3 p{};
  double s = 0;  // arc length from the first sample (m)
};

// Keeps the first point, then each point at least `spacing` (m, along the path) past the last
// one kept, and the last point; and a point wherever the straight segment from the last one
// kept to the next would pass farther than max_deviation from the points between them (the
// polyline through the waypoints then keeps the path's clearance less max_deviation; the
// spline through them may bulge a little past it. With spacing alone a segment cuts the
// corners of the A* path).
std::vector<Vec3> thin_path(const std::vector<Vec3>& path, double spacing,
                            double max_deviation = std::numeric_limits<double>::infinity());

// Centripetal (alpha = 0.5) Catmull-Rom spline through pts (end tangents by reflection),
// sampled about every ds metres; passes through every point. One point gives one sample.
std::vector<SplineSample> catmull_rom(const std::vector<Vec3>& pts, double ds);

class CarrotTracker {
 public:
  void reset(std::vector<SplineSample> samples);
  bool empty() const { return samples_.empty(); }
  // Advances the closest sample (searched from the current one to window_m ahead; never
  // backwards) and returns the carrot: the sample lookahead_m further along the spline.
  // If max_chord_m > 0 the carrot is pulled back so that the straight line from pos to it
  // stays within max_chord_m of the spline samples it skips, plus the excess of the
  // vehicle's offset over max_chord_m fading to 0 at the carrot: no corner cutting on bends,
  // the full lookahead on a straight stretch however far off the spline the vehicle is.
  Vec3 update(const Vec3& pos, double lookahead_m, double window_m = 6.0, double max_chord_m = 0);
  // Speed from which the vehicle can still slow to sqrt(max_lateral_accel / curvature) at
  // every sample within horizon_m ahead of the closest one, decelerating at max_decel:
  // min over samples j of sqrt(max_lateral_accel / kappa_j + 2 max_decel (s_j - s_closest)).
  // kappa_j is the curvature of the circle through the samples about chord_m before and
  // after j (Menger curvature; a chord of ~1 m smooths the spline's knots). Infinity when no
  // sample ahead bends.
  double bend_speed_limit(double max_lateral_accel, double max_decel, double horizon_m,
                          double chord_m = 0.5) const;
  size_t closest_index() const { return idx_; }
  double closest_s() const { return samples_.empty() ? 0 : samples_[idx_].s; }
  double remaining_m() const { return samples_.empty() ? 0 : samples_.back().s - closest_s(); }
  const Vec3& carrot() const { return carrot_; }
  const std::vector<SplineSample>& samples() const { return samples_; }

 private:
  std::vector<SplineSample> samples_;
  size_t idx_ = 0;
  Vec3 carrot_{};
};

}  // namespace cavern::explore

#endif
