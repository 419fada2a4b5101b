// The sensing of a scenario without a world: no LIDAR, no obstacles, no monitor.
#include "core/sensing_null.hpp"

#include <cmath>

#include "core/sensing.hpp"

namespace cavern {
namespace {

double null_nearest(void*, const double*, size_t* idx) {
  if (idx) *idx = 0;
  return INFINITY;
}
double null_box(void*, const double*, const double*) { return INFINITY; }
size_t null_within(void*, const double*, double, size_t*, size_t) { return 0; }
size_t null_knn(void*, const double*, size_t, size_t*) { return 0; }

class NullSensing final : public Sensing {
 public:
  NullSensing() { obs_ = {nullptr, 0, nullptr, &null_nearest, &null_box, &null_within, &null_knn}; }
  bool has_lidar() const override { return false; }
  void record_pose(double, const double*, const double*) override {}
  const cavern_scan* poll_scan(double) override { return nullptr; }
  const cavern_obstacles* obstacles() const override { return &obs_; }
  const cavern_obstacles* sensed_obstacles() const override { return &obs_; }
  bool sensed_in_box(const double*, const double*) const override { return false; }
  void set_extra_obstacles(std::vector<double>) override {}
  void monitor_step(double, const double*, const double*, double) override {}
  GroundTruth monitor() const override { return {}; }
  double clearance_now() const override { return NAN; }
  void save_scan(const std::string&) const override {}
  long scans() const override { return 0; }
  double cpu_lidar_s() const override { return 0; }
  double cpu_obstacles_s() const override { return 0; }
  double cpu_monitor_s() const override { return 0; }
  size_t triangles() const override { return 0; }
  bool start_pose(double*, double*) const override { return false; }
  const std::vector<double>& free_centres() const override { return none_; }

 private:
  cavern_obstacles obs_{};
  std::vector<double> none_;
};

}  // namespace

std::unique_ptr<Sensing> make_null_sensing() { return std::make_unique<NullSensing>(); }

}  // namespace cavern
