// The scenario file (DESIGN.md §Scenario JSON): parsed, validated, resolved.
#ifndef CAVERN_CORE_SCENARIO_HPP
#define CAVERN_CORE_SCENARIO_HPP

#include <optional>
#include <string>
#include <vector>

#include "core/json_io.hpp"
#include "core/unknown_space.hpp"

namespace cavern {

struct PluginSpec {
  std::string plugin;
  Json params = Json::object();
  std::string ptr;  // JSON pointer of the section, e.g. "/filters/0"
};

struct TimingConfig {
  double physics_dt_s = 0.001;
  double control_dt_s = 0.01;
};

struct WorldConfig {
  bool present = false;
  std::string mesh;         // absolute path; empty when the world is a generated cave
  std::string cave_preset;  // "cave": {"preset", "seed"}: generated and cached on first use
  int cave_seed = 1;
  std::vector<double> translation{0, 0, 0};
  std::vector<double> rpy_deg{0, 0, 0};
  double scale = 1.0;
  std::vector<double> start_position{0, 0, 1.5};
  double start_yaw_deg = 0.0;
  bool start_given = false;  // false: a generated cave's own start pose is used
  std::string free_grid;     // optional ground-truth free-space grid (absolute path)
};

struct EstimateBound {
  double position_m = 0.0;
  double velocity_mps = 0.0;
  double attitude_deg = 0.0;
  double rate_dps = 0.0;
  double correlation_s = 0.2;  // time constant of the bounded estimate error
};

struct DisturbanceConfig {
  std::string model = "none";              // none | bounded_random | constant | steps
  double max_force_n = 0.0;                // per-axis bound |d_i| <= max_force_n (N)
  double correlation_s = 0.5;              // bounded_random: time constant
  std::vector<double> direction{1, 0, 0};  // constant/steps: direction of the force
  double period_s = 2.0;                   // steps: on for period_s, off for period_s
};

struct StopConfig {
  bool on_collision = false;
  double on_explored = -1.0;  // coverage fraction, < 0 = never
};

struct OutputConfig {
  double log_rate_hz = 50.0;
  int scan_every = 10;  // save every N-th scan as PLY (0 = none)
  double scans_from_s = 0;  // scans taken before this simulated time are not saved
  int traj_every = 10;  // save the filter's backup trajectory every N control ticks (0 = none)
  bool log_state = false;  // append the plant's whole state (state.<name>) to timeseries.csv
};

struct Scenario {
  std::string file;  // as given, with any --patch and --set named (used in messages)
  std::string dir;   // folder of the file: relative paths resolve against it
  std::string name;
  std::string description;
  int seed = 1;
  double duration_s = 10.0;
  TimingConfig timing;
  WorldConfig world;
  PluginSpec vehicle;
  PluginSpec backup;
  PluginSpec planner;
  std::vector<PluginSpec> filters;
  std::optional<Json> lidar;  // validated by the LIDAR's own table
  int keep_scans = 1;         // sensors.obstacles.keep_scans: scans in the filters' cloud
  // sensors.obstacles.index: "windowed" (a forest of scan trees, cheap updates) or "single"
  // (one tree rebuilt over the window at every scan: queries about 2x faster, updates 6x
  // dearer with 10 scans kept, 11x with 30).
  std::string obstacle_index = "windowed";
  // sensors.obstacles.keep_near_m / keep_near_voxel_m: points of scans that left the window
  // stay in the cloud while within this distance of the sensor, one per voxel (0 = off).
  double keep_near_m = 0;
  double keep_near_voxel_m = 0.05;
  // sensors.obstacles.unknown: {within_m, cell_m, start_free_m}; the faces of unknown space
  // near the vehicle are obstacles to the filters (core/unknown_space.hpp; within_m 0 = off).
  UnknownFaces unknown;
  EstimateBound estimate;
  DisturbanceConfig disturbance;
  StopConfig stop;
  OutputConfig output;
  std::vector<std::string> plugin_path;  // absolute
  std::string variant;                   // set by campaigns

  // Physics steps per control tick (validated to be an integer).
  int control_ratio() const;
  // The fully resolved scenario: every key with its effective value.
  Json resolved() const;
};

// Reads, applies overrides (--set /ptr=value), validates. Throws InputError.
// A campaign variant is a merge patch (RFC 7386) applied before the --set overrides.
struct ScenarioOverrides {
  std::vector<std::string> sets;
  std::optional<int> seed;
  std::string patch_file;  // JSON merge patch file, may be empty
  std::string variant;     // recorded in outputs
};
Scenario load_scenario(const std::string& path, const ScenarioOverrides& o = {});
// The same from an already-parsed document (campaign variants are merge patches on it).
// Messages name `label` (by default `file`); relative paths resolve against `file`'s folder.
Scenario parse_scenario(const Json& doc, const std::string& file, const std::string& label = "");

}  // namespace cavern

#endif  // CAVERN_CORE_SCENARIO_HPP
