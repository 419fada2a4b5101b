// Reading a run folder (DESIGN.md §Outputs of a run) for the viewer.
//
// Required: summary.json, timeseries.csv (columns read by header name: t, x, y, z are
// required; speed, roll, pitch, yaw, vdes_speed, vsafe_speed, h_T, lambda, backup_active,
// cloud_dist_m, clearance_m, collided, coverage are used when present; other columns are
// ignored), scenario.json (the resolved scenario; world.mesh or world.cave locate the mesh).
// Optional: scans/scan_NNNNNN.ply, filter/trajectories.csv, map.bt, planner.jsonl or
// planner.csv (formats in viewer/README_SECTION.md and below).
//
// Every defect is a cavern::InputError "<file>: <what was expected>".
#ifndef CAVERN_VIEWER_RUN_DATA_HPP
#define CAVERN_VIEWER_RUN_DATA_HPP

#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/json_io.hpp"

namespace cavern::viewer {

using P3 = std::array<double, 3>;

// A CSV file with one header row; numbers parse as double ("nan", "" and "null" give NaN).
struct Table {
  std::string file;
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;  // cols[c][row]
  size_t rows() const { return cols.empty() ? 0 : cols[0].size(); }
  bool has(const std::string& name) const;
  // The column, or throws InputError naming the file and the missing column.
  const std::vector<double>& col(const std::string& name) const;
  // The column or nullptr.
  const std::vector<double>* find(const std::string& name) const;
};
Table read_csv(const std::string& path);

// One logged sample, interpolated at a time.
struct Sample {
  double t = 0;
  P3 pos{0, 0, 0};
  P3 vel{0, 0, 0};
  double speed = 0, roll = 0, pitch = 0, yaw = 0;
  double vdes_speed = NAN, vsafe_speed = NAN, h_T = NAN, lambda = NAN;
  double clearance = NAN, cloud_dist = NAN;
  int backup_active = -1;
  bool collided = false;
};

// filter/trajectories.csv: the backup trajectory of one control tick.
struct BackupTrajectory {
  double t = 0;  // when it was computed
  struct Point {
    double ts = 0;  // time along the backup trajectory (s from its start)
    P3 p{0, 0, 0}, lo{0, 0, 0}, hi{0, 0, 0};
    double h = NAN;
  };
  std::vector<Point> points;
};

// Planner diagnostics at one time; it holds until the next snapshot.
struct PlannerSnapshot {
  double t = 0;
  std::vector<P3> path, spline;
  std::optional<P3> carrot;
  struct Frontier {
    P3 centroid{0, 0, 0};
    double size = 0;
    std::vector<P3> points;
  };
  std::vector<Frontier> frontiers;
};

struct ScanFile {
  double t = 0;
  std::string path;
};

class RunData {
 public:
  // Loads the required files and indexes the optional ones (scans are read on demand).
  static RunData load(const std::string& dir);

  std::string dir;
  Json summary;
  Json scenario;
  Table ts;
  std::vector<BackupTrajectory> backup;  // by time
  std::vector<PlannerSnapshot> planner;  // by time
  std::vector<ScanFile> scans;           // by time
  std::string map_file;                  // map.bt if present
  std::string planner_file;              // the planner file read, if any

  double t_begin() const;
  double t_end() const;
  Sample at(double t) const;  // linear interpolation (attitude: nearest)
  size_t index_at_or_before(double t) const;
  // Circular mean of the heading (rad) over [t - window, t], from the velocity when moving.
  double heading(double t, double window_s = 0.6) const;

  const BackupTrajectory* backup_at(double t) const;  // latest with .t <= t
  const PlannerSnapshot* planner_at(double t) const;
  const ScanFile* scan_at(double t) const;

  // The scenario's mesh transform: v_world = T + R(rpy) * (scale * v).
  P3 translation() const;
  P3 rpy_deg() const;
  double scale() const;
  bool has_world() const;
  // world.mesh, or the cached generated cave; empty when the run has no world.
  // Throws InputError when the run has a world whose mesh cannot be found.
  std::string mesh_path(const std::string& override_mesh = "") const;

 private:
  std::vector<Sample> samples_;
};

// The cached mesh of a generated cave: $CAVERN_CACHE_DIR/<preset>-<seed>*.ply, then
// ~/.cache/cavern/caves/<preset>-<seed>*.ply (also searched in the build tree's cache folder
// CAVERN_CAVE_CACHE when set). Empty if none is found.
std::string find_cached_cave(const std::string& preset, long seed);

// Binary (little/big endian) or ASCII PLY vertices: x, y, z as float or double.
// Throws InputError naming the file for anything else.
std::vector<float> read_ply_points(const std::string& path);

// planner.jsonl / planner.csv readers (see README_SECTION.md).
std::vector<PlannerSnapshot> read_planner_jsonl(const std::string& path);
std::vector<PlannerSnapshot> read_planner_csv(const std::string& path);

}  // namespace cavern::viewer

#endif
