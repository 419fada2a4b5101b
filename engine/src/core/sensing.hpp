// What the run loop needs from the world: LIDAR scans, the obstacle cloud filters see, and the
// ground-truth monitor. Implemented in engine/src/world (heavy headers stay there).
#ifndef CAVERN_CORE_SENSING_HPP
#define CAVERN_CORE_SENSING_HPP

#include <memory>
#include <string>
#include <vector>

#include "cavern/plugin_abi.h"
#include "core/scenario.hpp"

namespace cavern {

struct GroundTruth {
  bool enabled = false;
  bool collided = false;
  int collisions = 0;              // contact episodes
  double first_collision_t = NAN;  // s
  double min_clearance_m = NAN;    // sphere surface to mesh
  double last_clearance_m = NAN;   // lower bound at the latest step
  long exact_queries = 0;          // full distance queries paid
};

class Sensing {
 public:
  virtual ~Sensing() = default;
  virtual bool has_lidar() const = 0;
  // Records the body pose (position, roll/pitch/yaw) at physics time t, for the spinning LIDAR.
  virtual void record_pose(double t, const double* position, const double* rpy) = 0;
  // At a control tick at time t: if a revolution completed at or before t, casts it, rebuilds
  // the obstacle cloud and returns the scan (valid until the next call); else nullptr.
  virtual const cavern_scan* poll_scan(double t) = 0;
  // The cloud filters see: fixed between scans; empty before the first scan. It holds the
  // extra points too (set_extra_obstacles), which sensed_obstacles() leaves out.
  virtual const cavern_obstacles* obstacles() const = 0;
  virtual const cavern_obstacles* sensed_obstacles() const = 0;
  // True if a point of the sensed cloud lies in the box [lo, hi].
  virtual bool sensed_in_box(const double* lo, const double* hi) const = 0;
  // Points that are obstacles to the filters until the next scan (unknown_space.hpp).
  virtual void set_extra_obstacles(std::vector<double> points) = 0;
  // Ground truth between two physics positions; max_speed bounds the speed over the step.
  virtual void monitor_step(double t, const double* p_prev, const double* p, double max_speed) = 0;
  // Cheap: no distance query.
  virtual GroundTruth monitor() const = 0;
  // Exact clearance (sphere surface to mesh) at the latest step; NaN without a world.
  virtual double clearance_now() const = 0;
  // Writes the latest scan as binary PLY.
  virtual void save_scan(const std::string& path) const = 0;
  // Number of scans completed so far.
  virtual long scans() const = 0;
  // Process CPU seconds spent in ray casting, in building the obstacle cloud's index from the
  // scans and in the monitor.
  virtual double cpu_lidar_s() const = 0;
  virtual double cpu_obstacles_s() const = 0;
  virtual double cpu_monitor_s() const = 0;
  // Triangles in the loaded world (0 without one).
  virtual size_t triangles() const = 0;
  // A generated cave's start pose (position m, yaw deg); false when the world has none.
  virtual bool start_pose(double* position, double* yaw_deg) const = 0;
  // Centres of the ground-truth free-space voxels (3 per voxel) for coverage; empty if none.
  virtual const std::vector<double>& free_centres() const = 0;
};

// The world of a scenario (mesh or generated cave), its LIDAR and monitor.
// radius is the vehicle's collision radius. Throws InputError for bad meshes.
std::unique_ptr<Sensing> make_sensing(const Scenario& sc, double radius, int threads);

// Checks the sensing part of a scenario (the LIDAR's keys) without loading the world.
// Throws InputError naming the file and pointer.
void check_sensing_config(const Scenario& sc);

}  // namespace cavern

#endif  // CAVERN_CORE_SENSING_HPP
