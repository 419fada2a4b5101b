#include "core/sim.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "cavern/sdk.hpp"
#include "core/coverage.hpp"
#include "core/errors.hpp"
#include "core/random.hpp"
#include "core/sensing.hpp"
#include "core/unknown_space.hpp"
#include "world/obstacles.hpp"

namespace cavern {
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = M_PI / 180.0;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool all_finite(const double* v, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

double norm3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

Json num_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(); }

// Finds the index of the first of three consecutive state names (e.g. roll, pitch, yaw).
int find_triple(const cavern_vehicle_info& info, std::initializer_list<const char*> names) {
  if (!info.state_names) return -1;
  const char* first = *names.begin();
  for (uint32_t i = 0; i + 2 < info.state_dim; ++i) {
    if (!info.state_names[i] || std::string(info.state_names[i]) != first) continue;
    bool ok = true;
    int k = 0;
    for (const char* n : names) {
      const char* s = info.state_names[i + k];
      ok = ok && s && std::string(s) == n;
      ++k;
    }
    if (ok) return static_cast<int>(i);
  }
  return -1;
}

int make_vehicle_cb(void* ctx, const char* patch_json, cavern_vehicle_ref* out, char* err,
                    size_t err_len) {
  auto* hc = static_cast<HostContext*>(ctx);
  try {
    Json params = hc->sc->vehicle.params;
    if (patch_json && *patch_json) merge_patch(params, Json::parse(patch_json));
    PluginInstance inst = hc->reg->create(CAVERN_KIND_VEHICLE, hc->sc->vehicle.plugin, params,
                                          nullptr, hc->sc->file, "/vehicle");
    out->self = inst.self();
    out->vt = inst.vtable<cavern_vehicle_vtable>();
    hc->extra_vehicles.push_back(std::move(inst));
    return 0;
  } catch (const std::exception& e) {
    sdk::write_error(err, err_len, e.what());
    return 1;
  }
}

// Percentile of a sample (nearest rank), NaN when empty.
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  size_t k = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(k, v.size() - 1)];
}

// Rows written straight to a file of the run folder (which is renamed only when complete),
// so that a long run's memory does not grow with its timeseries.
class Csv {
 public:
  explicit Csv(fs::path path) : path_(std::move(path)), out_(path_, std::ios::binary) {
    if (!out_) throw RuntimeError(located(path_.string(), "", "cannot create file"));
  }
  std::ostream& stream() { return out_; }
  void close() {
    out_.close();
    if (!out_) throw RuntimeError(located(path_.string(), "", "write failed"));
  }
  void header(const std::vector<std::string>& cols) {
    for (size_t i = 0; i < cols.size(); ++i) out_ << (i ? "," : "") << cols[i];
    out_ << '\n';
  }
  Csv& operator<<(double v) {
    sep();
    out_ << format_double(v);
    return *this;
  }
  Csv& integer(long v) {
    sep();
    out_ << v;
    return *this;
  }
  void end() {
    out_ << '\n';
    first_ = true;
  }

 private:
  void sep() {
    if (!first_) out_ << ',';
    first_ = false;
  }
  fs::path path_;
  std::ofstream out_;
  bool first_ = true;
};

// summary.json's barrier_change_m: where h_T is lost and regained. Each change of h_T between
// two consecutive control ticks (both finite, clipped at kBarrierClipM from above: far from
// everything the barrier is large and its changes say nothing about safety) goes to one cause:
//   scan    a scan arrived at this tick, so the filters' cloud (and unknown faces) changed;
//   blend   no scan, and the previous tick's lambda (the chain's minimum) was not 0, or was
//           not reported: the vehicle flew a command with nominal in it for one period;
//   backup  no scan and the previous lambda was 0: it flew the backup for that period.
// Per cause: ticks, loss (the sum of the decreases), gain (of the increases) and entries (the
// ticks where h_T went from >= 0 to < 0). Summed over the causes, gain - loss telescopes to
// the change of the clipped h_T from the first tick with one to the last.
constexpr double kBarrierClipM = 1.0;
class BarrierBudget {
 public:
  void add(double h, double prev_lambda, bool scan_arrived) {
    if (!std::isfinite(h)) return;
    h = std::min(h, kBarrierClipM);
    if (have_prev_) {
      Cause& c = scan_arrived ? causes_[0] : (prev_lambda == 0.0 ? causes_[2] : causes_[1]);
      ++c.ticks;
      (h < prev_ ? c.loss : c.gain) += std::abs(h - prev_);
      if (prev_ >= 0 && h < 0) ++c.entries;
    }
    prev_ = h;
    have_prev_ = true;
  }
  Json json() const {
    Json j = Json::object();
    const char* names[3] = {"scan", "blend", "backup"};
    for (int i = 0; i < 3; ++i)
      j[names[i]] = {{"ticks", causes_[i].ticks},
                     {"loss", causes_[i].loss},
                     {"gain", causes_[i].gain},
                     {"entries", causes_[i].entries}};
    return j;
  }
  bool empty() const { return !have_prev_; }

 private:
  struct Cause {
    long ticks = 0, entries = 0;
    double loss = 0, gain = 0;
  };
  Cause causes_[3];
  double prev_ = 0;
  bool have_prev_ = false;
};

}  // namespace

std::unique_ptr<PluginSet> make_plugin_set(const Scenario& sc, const PluginRegistry& reg) {
  auto ps = std::make_unique<PluginSet>();
  HostContext& hc = ps->hc;
  hc.sc = &sc;
  hc.reg = &reg;
  ps->plant = reg.create(CAVERN_KIND_VEHICLE, sc.vehicle.plugin, sc.vehicle.params, nullptr,
                         sc.file, "/vehicle");
  const auto* vvt = ps->plant.vtable<cavern_vehicle_vtable>();
  cavern_vehicle_info& info = ps->info;
  if (vvt->info(ps->plant.self(), &info) != 0)
    throw RuntimeError("vehicle " + sc.vehicle.plugin + ": info failed: " + ps->plant.last_error());
  if (info.state_dim < 6 || info.state_dim > CAVERN_MAX_STATE || info.input_dim < 1 ||
      info.input_dim > CAVERN_MAX_INPUT || !(info.collision_radius_m > 0) || !(info.mass_kg > 0))
    throw RuntimeError("vehicle " + sc.vehicle.plugin + ": info out of range (state_dim " +
                       std::to_string(info.state_dim) + ", input_dim " +
                       std::to_string(info.input_dim) + ")");
  ps->backup = reg.create(CAVERN_KIND_BACKUP, sc.backup.plugin, sc.backup.params, nullptr, sc.file,
                          "/backup");
  hc.host.struct_size = sizeof(cavern_host);
  hc.host.vehicle = {ps->plant.self(), vvt};
  hc.host.backup = {ps->backup.self(), ps->backup.vtable<cavern_backup_vtable>()};
  hc.host.uncertainty = {sc.estimate.position_m, sc.estimate.velocity_mps,
                         sc.estimate.attitude_deg * kDeg, sc.estimate.rate_dps * kDeg,
                         sc.disturbance.model == "none" ? 0.0 : sc.disturbance.max_force_n};
  hc.host.control_dt_s = sc.timing.control_dt_s;
  hc.host.physics_dt_s = sc.timing.physics_dt_s;
  hc.host.make_vehicle = &make_vehicle_cb;
  hc.host.host_ctx = &hc;
  ps->planner = reg.create(CAVERN_KIND_PLANNER, sc.planner.plugin, sc.planner.params, &hc.host,
                           sc.file, "/planner");
  for (const auto& f : sc.filters)
    ps->filters.push_back(
        reg.create(CAVERN_KIND_FILTER, f.plugin, f.params, &hc.host, sc.file, f.ptr));
  if (sc.unknown.within_m > 0) {  // the faces come from the map the planner builds of scans
    if (!sc.lidar)
      throw InputError(
          located(sc.file, "/sensors/obstacles/unknown", "needs a LIDAR (sensors.lidar)"));
    if (!ps->planner.vtable<cavern_planner_vtable>()->known)
      throw InputError(located(
          sc.file, "/sensors/obstacles/unknown",
          "needs a planner with a map (known()); planner " + sc.planner.plugin + " has none"));
    const auto* pvt = ps->planner.vtable<cavern_planner_vtable>();
    if (sc.unknown.occupied && !CAVERN_VTABLE_HAS(pvt, cavern_planner_vtable, cell_state))
      throw InputError(located(sc.file, "/sensors/obstacles/unknown/occupied",
                               "needs a planner whose map tells free from occupied (cell_state()); "
                               "planner " +
                                   sc.planner.plugin + " has none"));
  }
  return ps;
}

const std::vector<std::string>& timing_summary_keys() {
  static const std::vector<std::string> k{"wall_time_s", "rtf", "cpu_s", "filter_call_us"};
  return k;
}

RunResult run_scenario(const Scenario& sc, const RunOptions& opt, const PluginRegistry& reg) {
  const auto wall_start = std::chrono::steady_clock::now();
  const double cpu_start = process_cpu_s();

  std::unique_ptr<PluginSet> ps = make_plugin_set(sc, reg);
  PluginInstance& plant = ps->plant;
  PluginInstance& backup = ps->backup;
  PluginInstance& planner = ps->planner;
  std::vector<PluginInstance>& filters = ps->filters;
  const cavern_vehicle_info& info = ps->info;
  const auto* vvt = plant.vtable<cavern_vehicle_vtable>();
  const auto* bvt = backup.vtable<cavern_backup_vtable>();
  const auto* pvt = planner.vtable<cavern_planner_vtable>();
  const size_t n = info.state_dim, m = info.input_dim;

  // ---- world
  std::unique_ptr<Sensing> sensing = make_sensing(sc, info.collision_radius_m, opt.threads);

  // ---- output folder (built aside, renamed at the end)
  const std::string out_dir =
      opt.out_dir.empty() ? "runs/" + sc.name + "-" + std::to_string(sc.seed) : opt.out_dir;
  const fs::path final_dir = fs::absolute(out_dir).lexically_normal();
  fs::path work_dir = final_dir;
  work_dir += ".partial-" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(work_dir, ec);
  fs::create_directories(work_dir, ec);
  if (ec) throw RuntimeError(located(work_dir.string(), "", "cannot create run folder"));
  struct Cleanup {
    fs::path dir;
    bool armed = true;
    ~Cleanup() {
      std::error_code e;
      if (armed) fs::remove_all(dir, e);
    }
  } cleanup{work_dir};
  if (sc.output.scan_every > 0 && sensing->has_lidar()) fs::create_directories(work_dir / "scans");

  // ---- state
  const double dt = sc.timing.physics_dt_s;
  const int ratio = sc.control_ratio();
  const long total_steps = std::lround(sc.duration_s / dt);
  const long log_every = std::max(1L, std::lround(1.0 / (sc.output.log_rate_hz * dt)));

  double x[CAVERN_MAX_STATE] = {0}, xhat[CAVERN_MAX_STATE] = {0}, u[CAVERN_MAX_INPUT] = {0};
  double start_pos[3] = {0, 0, 0}, start_yaw = 0;
  {
    const auto& p = sc.world.start_position;
    double pos[3] = {p[0], p[1], p[2]};
    double yaw_deg = sc.world.start_yaw_deg;
    if (!sc.world.start_given) sensing->start_pose(pos, &yaw_deg);
    std::copy(pos, pos + 3, start_pos);
    start_yaw = yaw_deg;
    if (vvt->hover_state(plant.self(), pos, yaw_deg * kDeg, x) != 0 || !all_finite(x, n))
      throw RuntimeError("vehicle " + sc.vehicle.plugin +
                         ": hover_state failed: " + plant.last_error());
  }
  const int att = find_triple(info, {"roll", "pitch", "yaw"});
  const int rate = find_triple(info, {"wx", "wy", "wz"});

  // Random streams: one per source.
  Rng rng_dist(stream_seed(static_cast<uint64_t>(sc.seed), "disturbance"));
  Rng rng_est(stream_seed(static_cast<uint64_t>(sc.seed), "estimate"));
  const bool dist_random = sc.disturbance.model == "bounded_random";
  BoundedProcess dproc[3];
  for (auto& p : dproc)
    p = BoundedProcess(dist_random ? sc.disturbance.max_force_n : 0, sc.disturbance.correlation_s,
                       dt);
  double dir[3];
  {
    const auto& d = sc.disturbance.direction;
    double nrm = std::hypot(d[0], d[1], d[2]);
    for (int i = 0; i < 3; ++i) dir[i] = d[i] / nrm;
  }
  // Estimate error per state entry (0 for entries without a declared bound).
  std::vector<BoundedProcess> eproc(n);
  auto set_bound = [&](int first, double bound) {
    if (first < 0) return;
    for (int i = 0; i < 3; ++i)
      eproc[static_cast<size_t>(first + i)] =
          BoundedProcess(bound, sc.estimate.correlation_s, sc.timing.control_dt_s);
  };
  set_bound(0, sc.estimate.position_m);
  set_bound(3, sc.estimate.velocity_mps);
  set_bound(att, sc.estimate.attitude_deg * kDeg);
  set_bound(rate, sc.estimate.rate_dps * kDeg);

  double d[3] = {0, 0, 0};

  double v_des[4] = {0, 0, 0, 0}, v_cmd[4] = {0, 0, 0, 0};
  double h_T = kNaN, lambda = kNaN, cloud_dist = kNaN;
  int backup_active = -1;
  bool planner_done = false;
  bool interrupted = false;

  // Trajectory buffer for filters that report one.
  // Streamed into the run folder (which is renamed only when complete): a long run's file
  // is large (0.76 GB for 40 min of paper_cave), and an in-memory buffer that doubles would
  // stall the loop while it copies.
  std::vector<cavern_traj_sample> traj(512);
  const bool write_traj = sc.output.traj_every > 0 && !filters.empty();
  std::optional<Csv> traj_file;
  if (write_traj) {
    fs::create_directories(work_dir / "filter");
    traj_file.emplace(work_dir / "filter" / "trajectories.csv");
    traj_file->stream() << "tick,t,k,ts,x,y,z,lo_x,lo_y,lo_z,hi_x,hi_y,hi_z,h\n";
  }

  // ---- metrics
  long faults = 0;
  std::vector<std::string> fault_msgs;
  auto fault = [&](const std::string& what) {
    ++faults;
    if (fault_msgs.size() < 20) fault_msgs.push_back(what);
  };
  double min_barrier = kNaN, min_cloud = kNaN, max_speed = 0, dist_flown = 0;
  BarrierBudget barrier_budget;
  double prev_lambda = kNaN;  // the chain's lambda at the previous control tick
  double sum_speed = 0, sum_des = 0, sum_interv = 0;
  long n_log = 0, n_interv = 0, n_barrier = 0, n_barrier_negative = 0;
  std::vector<double> filter_us;
  filter_us.reserve(std::min<size_t>(static_cast<size_t>(total_steps / ratio + 1), 1u << 20));
  double cpu_physics = 0, cpu_filters = 0, cpu_planner = 0, cpu_io = 0, cpu_mapping = 0;
  long scans_saved = 0;
  std::vector<bool> sees_unknown;  // per filter: the faces of unknown space or not
  for (const auto& f : sc.filters) sees_unknown.push_back(sc.unknown.for_filter(f.plugin));
  double unknown_faces_sum = 0;  // sensors.obstacles.unknown: faces given to the filters
  long unknown_scans = 0;

  // Coverage: share of ground-truth free voxels whose map cell is known (coverage.hpp).
  const std::vector<double>& free_c = sensing->free_centres();
  const bool has_coverage = pvt->known != nullptr && !free_c.empty();
  CoverageTracker cover(has_coverage ? free_c : std::vector<double>());
  double explored_t = kNaN;
  const long coverage_every = std::max(1L, std::lround(1.0 / dt));  // once per simulated second
  // The planner's map: 1 per point whose cell it knows (known()), or the cell's CAVERN_CELL_*
  // state (cell_state(), for the occupied faces); false (a fault) when the call fails.
  const bool use_cell_state = sc.unknown.occupied;
  auto map_query = [&](bool states, const double* p, size_t count, uint8_t* out) {
    const char* what = states ? "cell_state" : "known";
    if ((states ? pvt->cell_state : pvt->known)(planner.self(), p, count, out) == 0) return true;
    fault("planner " + sc.planner.plugin + ": " + what + " failed: " + planner.last_error());
    return false;
  };
  auto map_known = [&](const double* p, size_t count, uint8_t* out) {
    return map_query(false, p, count, out);
  };
  auto map_cells = [&](const double* p, size_t count, uint8_t* out) {
    return map_query(use_cell_state, p, count, out);
  };
  auto update_coverage = [&](double now) {
    if (!cover.update(now, map_known)) return;
    if (std::isnan(explored_t) && sc.stop.on_explored >= 0 &&
        cover.coverage() >= sc.stop.on_explored)
      explored_t = now;
  };
  // Outside the cave: no ground-truth free voxel centre (0.5 m grid, 0.25 m clearance) within
  // kOutsideM. There is no contact physics: after a contact the vehicle can pass through a wall
  // and fly on outside, where its map grows without coverage. Checked once per simulated second.
  constexpr double kOutsideM = 1.0;
  Obstacles free_index;
  if (!free_c.empty()) free_index.set_points(free_c);
  double outside_s = 0, first_outside_t = kNaN;
  Csv ts(work_dir / "timeseries.csv");
  {
    std::vector<std::string> cols = {"t", "x", "y", "z", "vx", "vy", "vz", "speed"};
    if (att >= 0) cols.insert(cols.end(), {"roll", "pitch", "yaw"});
    cols.insert(cols.end(),
                {"vdes_x",        "vdes_y",       "vdes_z",      "vdes_yawrate",  "vdes_speed",
                 "vsafe_x",       "vsafe_y",      "vsafe_z",     "vsafe_yawrate", "vsafe_speed",
                 "dist_x",        "dist_y",       "dist_z",      "h_T",           "lambda",
                 "backup_active", "cloud_dist_m", "clearance_m", "collided",      "coverage"});
    if (sc.output.log_state)
      for (size_t i = 0; i < n; ++i)
        cols.push_back("state." + (info.state_names && info.state_names[i]
                                       ? std::string(info.state_names[i])
                                       : std::to_string(i)));
    ts.header(cols);
  }
  Csv timing(work_dir / "timing.csv");
  std::ostream& timing_csv = timing.stream();
  timing_csv << "t,filter_us\n";

  // RK4 on the plant with the input and disturbance held over the step.
  double k1[CAVERN_MAX_STATE], k2[CAVERN_MAX_STATE], k3[CAVERN_MAX_STATE], k4[CAVERN_MAX_STATE],
      tmp[CAVERN_MAX_STATE];
  auto f = [&](const double* xs, double* out) {
    if (vvt->dynamics(plant.self(), xs, u, d, out) != 0)
      throw RuntimeError("vehicle " + sc.vehicle.plugin +
                         ": dynamics failed: " + plant.last_error());
  };
  auto rk4 = [&]() {
    f(x, k1);
    for (size_t i = 0; i < n; ++i) tmp[i] = x[i] + 0.5 * dt * k1[i];
    f(tmp, k2);
    for (size_t i = 0; i < n; ++i) tmp[i] = x[i] + 0.5 * dt * k2[i];
    f(tmp, k3);
    for (size_t i = 0; i < n; ++i) tmp[i] = x[i] + dt * k3[i];
    f(tmp, k4);
    for (size_t i = 0; i < n; ++i) x[i] += dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    if (vvt->normalize) vvt->normalize(plant.self(), x);
  };
  auto kin = [&](const double* xs) {
    cavern_kinematics k{};
    if (vvt->kinematics(plant.self(), xs, &k) != 0)
      throw RuntimeError("vehicle " + sc.vehicle.plugin +
                         ": kinematics failed: " + plant.last_error());
    return k;
  };
  // The backup policy's command; one that looks at the cloud (velocity_near) gets `obs`.
  const bool backup_near = CAVERN_VTABLE_HAS(bvt, cavern_backup_vtable, velocity_near);
  auto backup_cmd = [&](const cavern_kinematics& k, const cavern_obstacles* obs, double* out) {
    const int rc = backup_near ? bvt->velocity_near(backup.self(), &k, obs, out)
                               : bvt->velocity(backup.self(), &k, out);
    if (rc != 0 || !all_finite(out, 4)) {
      fault("backup " + sc.backup.plugin + ": velocity failed: " + backup.last_error());
      for (int i = 0; i < 4; ++i) out[i] = 0;
    }
  };

  const bool tty = opt.progress && isatty(STDERR_FILENO);
  auto last_progress = wall_start;
  double t = 0;
  double prev_pos[3] = {x[0], x[1], x[2]};
  {
    cavern_kinematics k0 = kin(x);
    sensing->record_pose(0.0, k0.position, k0.rpy);
  }
  long step = 0;
  for (; step < total_steps; ++step) {
    t = static_cast<double>(step) * dt;
    // ---------------- control tick
    if (step % ratio == 0) {
      const long tick = step / ratio;
      for (size_t i = 0; i < n; ++i) xhat[i] = x[i] + eproc[i].step(rng_est);
      const cavern_scan* scan = sensing->poll_scan(t);
      if (scan && sc.output.scan_every > 0 && t >= sc.output.scans_from_s &&
          (sensing->scans() - 1) % sc.output.scan_every == 0) {
        double c0 = process_cpu_s();
        char name[64];
        std::snprintf(name, sizeof name, "scan_%06ld.ply", sensing->scans() - 1);
        sensing->save_scan((work_dir / "scans" / name).string());
        ++scans_saved;
        cpu_io += process_cpu_s() - c0;
      }
      const cavern_obstacles* obs = sensing->obstacles();
      const cavern_obstacles* sensed = sensing->sensed_obstacles();
      const cavern_kinematics khat = kin(xhat);

      // planner
      double c0 = process_cpu_s();
      cavern_planner_input pin{t, khat, scan, sensed};
      cavern_planner_output pout{};
      if (pvt->plan(planner.self(), &pin, &pout) != 0 || !all_finite(pout.v_des, 4)) {
        fault("planner " + sc.planner.plugin + " at t=" + format_double(t) + ": " +
              (all_finite(pout.v_des, 4) ? planner.last_error() : "non-finite v_des"));
        for (double& v : v_des) v = 0;
      } else {
        std::copy(pout.v_des, pout.v_des + 4, v_des);
        planner_done = planner_done || pout.done != 0;
      }
      double c1 = process_cpu_s();
      cpu_planner += c1 - c0;
      // unknown space near the vehicle, from the map this scan went into, for the filters
      if (scan && sc.unknown.within_m > 0) {
        std::vector<double> faces = unknown_faces(
            sc.unknown, khat.position, start_pos,
            [&](const double* p, size_t count, uint8_t* out) {
              if (!map_cells(p, count, out))  // all free: no faces rather than all
                std::fill(out, out + count, uint8_t{CAVERN_CELL_FREE});
            },
            [&](const double* lo, const double* hi) {  // the sensed cloud has that wall
              return sensing->sensed_in_box(lo, hi);
            });
        cpu_mapping += process_cpu_s() - c1;
        unknown_faces_sum += static_cast<double>(faces.size() / 3);
        ++unknown_scans;
        sensing->set_extra_obstacles(std::move(faces));
      }

      // filter chain: wall and CPU time inside the filters' calls only (not the harness's
      // bookkeeping, nor the trajectory output)
      double chain_us = 0, chain_cpu = 0, traj_cpu = 0;
      std::copy(v_des, v_des + 4, v_cmd);
      h_T = kNaN;
      lambda = kNaN;
      backup_active = -1;
      const bool want_traj = sc.output.traj_every > 0 && tick % sc.output.traj_every == 0;
      for (size_t fi = 0; fi < filters.size(); ++fi) {
        const auto* fvt = filters[fi].vtable<cavern_filter_vtable>();
        cavern_filter_input fin{t, xhat, static_cast<uint32_t>(n), v_cmd,
                                sees_unknown[fi] ? obs : sensed};
        cavern_filter_output fout{};
        std::fill(fout.v_safe, fout.v_safe + 4, kNaN);
        fout.h_T = kNaN;
        fout.lambda = kNaN;
        fout.backup_active = -1;
        fout.traj = want_traj ? traj.data() : nullptr;
        fout.traj_capacity = want_traj ? static_cast<uint32_t>(traj.size()) : 0;
        const double p0 = process_cpu_s();
        const auto w0 = std::chrono::steady_clock::now();
        const int rc = fvt->filter(filters[fi].self(), &fin, &fout);
        const auto w1 = std::chrono::steady_clock::now();
        chain_cpu += process_cpu_s() - p0;
        chain_us += std::chrono::duration<double, std::micro>(w1 - w0).count();
        const bool bad_diag = (!std::isnan(fout.h_T) && !std::isfinite(fout.h_T)) ||
                              (!std::isnan(fout.lambda) && !std::isfinite(fout.lambda));
        if (rc != 0 || !all_finite(fout.v_safe, 4) || bad_diag) {
          fault("filter " + sc.filters[fi].plugin + " at t=" + format_double(t) + ": " +
                (rc != 0 ? std::string(filters[fi].last_error()) : "non-finite output") +
                " (fell back to the backup policy)");
          backup_cmd(khat, obs, v_cmd);
          backup_active = 1;
          lambda = 0.0;  // the backup policy took over entirely
          break;
        }
        std::copy(fout.v_safe, fout.v_safe + 4, v_cmd);
        if (std::isfinite(fout.h_T)) h_T = std::isnan(h_T) ? fout.h_T : std::min(h_T, fout.h_T);
        if (std::isfinite(fout.lambda))
          lambda = std::isnan(lambda) ? fout.lambda : std::min(lambda, fout.lambda);
        if (fout.backup_active >= 0) backup_active = std::max(backup_active, fout.backup_active);
        if (want_traj && fout.traj_count > 0) {
          const double q0 = process_cpu_s();
          std::ostream& traj_csv = traj_file->stream();
          for (uint32_t k = 0; k < std::min(fout.traj_count, fout.traj_capacity); ++k) {
            const auto& s = traj[k];
            traj_csv << tick << ',' << format_double(t) << ',' << k << ',' << format_double(s.t);
            for (double v : {s.position[0], s.position[1], s.position[2], s.box_lo[0], s.box_lo[1],
                             s.box_lo[2], s.box_hi[0], s.box_hi[1], s.box_hi[2], s.h})
              traj_csv << ',' << format_double(v);
            traj_csv << '\n';
          }
          traj_cpu += process_cpu_s() - q0;
        }
      }
      filter_us.push_back(chain_us);
      timing_csv << format_double(t) << ',' << format_double(std::round(chain_us * 1000) / 1000)
                 << '\n';
      cpu_filters += chain_cpu;
      cpu_io += traj_cpu;
      barrier_budget.add(h_T, prev_lambda, scan != nullptr);
      prev_lambda = lambda;
      if (std::isfinite(h_T)) {
        min_barrier = std::isnan(min_barrier) ? h_T : std::min(min_barrier, h_T);
        ++n_barrier;
        if (h_T < 0) ++n_barrier_negative;
      }
      if (std::isfinite(lambda)) {
        sum_interv += 1.0 - std::clamp(lambda, 0.0, 1.0);
        ++n_interv;
      } else if (!filters.empty()) {
        ++n_interv;  // a chain that reports no lambda but ran: counted as no intervention
      }
      // ground-truth cloud distance: the true position against the sensed cloud
      if (sensed && sensed->count > 0) {
        cloud_dist = sensed->nearest(sensed->ctx, x, nullptr) - info.collision_radius_m;
        min_cloud = std::isnan(min_cloud) ? cloud_dist : std::min(min_cloud, cloud_dist);
      }
      // velocity controller on the estimate
      if (vvt->controller(plant.self(), xhat, v_cmd, u) != 0 || !all_finite(u, m))
        throw RuntimeError("vehicle " + sc.vehicle.plugin + ": controller failed at t=" +
                           format_double(t) + ": " + plant.last_error());
    }

    // ---------------- disturbance
    if (dist_random) {
      for (int i = 0; i < 3; ++i) d[i] = dproc[i].step(rng_dist);
    } else if (sc.disturbance.model == "constant" || sc.disturbance.model == "steps") {
      bool on = sc.disturbance.model == "constant" ||
                static_cast<long>(std::floor(t / sc.disturbance.period_s)) % 2 == 1;
      for (int i = 0; i < 3; ++i) d[i] = on ? sc.disturbance.max_force_n * dir[i] : 0.0;
    }

    // ---------------- logging (state at time t, before the step)
    if (step % log_every == 0) {
      const double sp = norm3(x + 3);
      sum_speed += sp;
      sum_des += norm3(v_des);
      ++n_log;
      GroundTruth ms = sensing->monitor();
      ts << t << x[0] << x[1] << x[2] << x[3] << x[4] << x[5] << sp;
      if (att >= 0) ts << x[att] << x[att + 1] << x[att + 2];
      ts << v_des[0] << v_des[1] << v_des[2] << v_des[3] << norm3(v_des) << v_cmd[0] << v_cmd[1]
         << v_cmd[2] << v_cmd[3] << norm3(v_cmd) << d[0] << d[1] << d[2] << h_T << lambda;
      ts.integer(backup_active) << cloud_dist << sensing->clearance_now();
      ts.integer(ms.collided ? 1 : 0);
      ts << cover.coverage();
      if (sc.output.log_state)
        for (size_t i = 0; i < n; ++i) ts << x[i];
      ts.end();
    }

    // ---------------- physics
    const double c0 = process_cpu_s();
    rk4();
    cpu_physics += process_cpu_s() - c0;
    if (!all_finite(x, n))
      throw RuntimeError("vehicle " + sc.vehicle.plugin +
                         " produced a non-finite state at t=" + format_double(t + dt));
    const double sp = norm3(x + 3);
    max_speed = std::max(max_speed, sp);
    dist_flown += std::hypot(x[0] - prev_pos[0], x[1] - prev_pos[1], x[2] - prev_pos[2]);
    // Speed bound over the step: the larger end speed plus the acceleration headroom.
    sensing->monitor_step(t + dt, prev_pos, x, sp + 1.0);
    std::copy(x, x + 3, prev_pos);
    {
      cavern_kinematics k = kin(x);
      sensing->record_pose(t + dt, k.position, k.rpy);
    }

    if (sc.stop.on_collision && sensing->monitor().collided) {
      ++step;
      break;
    }
    if ((step + 1) % coverage_every == 0) {
      const double m0 = process_cpu_s();
      if (has_coverage) update_coverage(t + dt);
      if (!free_index.empty() && free_index.nearest({x[0], x[1], x[2]}) > kOutsideM) {
        outside_s += static_cast<double>(coverage_every) * dt;
        if (std::isnan(first_outside_t)) first_outside_t = t + dt;
      }
      cpu_mapping += process_cpu_s() - m0;
    }
    if (planner_done || !std::isnan(explored_t)) {
      ++step;
      break;
    }
    if (opt.stop && opt.stop->load(std::memory_order_relaxed)) {
      interrupted = true;
      ++step;
      break;
    }
    if (tty) {
      auto now = std::chrono::steady_clock::now();
      if (now - last_progress > std::chrono::milliseconds(500)) {
        last_progress = now;
        double wall = std::chrono::duration<double>(now - wall_start).count();
        double rtf = (t + dt) / std::max(wall, 1e-9);
        double eta = (sc.duration_s - t) / std::max(rtf, 1e-9);
        std::fprintf(stderr, "\r%s: t %.1f / %.1f s  rtf %.2f  eta %.0f s   ", sc.name.c_str(),
                     t + dt, sc.duration_s, rtf, eta);
      }
    }
  }
  if (tty) std::fprintf(stderr, "\r%*s\r", 70, "");
  const double sim_time = static_cast<double>(step) * dt;
  if (has_coverage) update_coverage(sim_time);

  // ---------------- outputs
  const double io0 = process_cpu_s();
  if (pvt->save_map) pvt->save_map(planner.self(), (work_dir / "map.bt").string().c_str());
  if (has_coverage) {
    Csv map_csv(work_dir / "coverage_map.csv");
    cover.write_map(map_csv.stream());
    map_csv.close();
  }
  ts.close();
  timing.close();
  {
    Json r = sc.resolved();
    write_file_atomic((work_dir / "scenario.json").string(), r.dump(2) + "\n");
  }
  if (traj_file) traj_file->close();
  cpu_io += process_cpu_s() - io0;

  GroundTruth ms = sensing->monitor();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  Json s;
  s["scenario"] = sc.name;
  s["variant"] = sc.variant.empty() ? Json() : Json(sc.variant);
  s["seed"] = sc.seed;
  s["cavern_version"] = CAVERN_VERSION;
  s["sim_time_s"] = sim_time;
  s["wall_time_s"] = wall;
  s["rtf"] = sim_time / std::max(wall, 1e-9);
  s["collided"] = ms.enabled ? Json(ms.collided) : Json();
  s["collisions"] = ms.enabled ? Json(ms.collisions) : Json();
  s["first_collision_t"] = num_or_null(ms.first_collision_t);
  s["min_clearance_m"] = num_or_null(ms.min_clearance_m);
  s["min_cloud_distance_m"] = num_or_null(min_cloud);
  s["min_barrier"] = num_or_null(min_barrier);
  s["barrier_negative_share"] =
      n_barrier ? Json(static_cast<double>(n_barrier_negative) / static_cast<double>(n_barrier))
                : Json(nullptr);
  s["barrier_change_m"] = barrier_budget.empty() ? Json(nullptr) : barrier_budget.json();
  s["mean_desired_speed_mps"] = n_log ? sum_des / static_cast<double>(n_log) : 0.0;
  s["mean_speed_mps"] = n_log ? sum_speed / static_cast<double>(n_log) : 0.0;
  s["max_speed_mps"] = max_speed;
  s["intervention_mean"] = n_interv ? Json(sum_interv / static_cast<double>(n_interv))
                                    : Json(filters.empty() ? 0.0 : kNaN);
  if (s["intervention_mean"].is_number_float() &&
      !std::isfinite(s["intervention_mean"].get<double>()))
    s["intervention_mean"] = nullptr;
  s["coverage"] = num_or_null(cover.coverage());
  s["outside_cave_s"] = free_index.empty() ? Json() : Json(outside_s);
  s["first_outside_cave_t"] = num_or_null(first_outside_t);
  s["explored_time_s"] = num_or_null(explored_t);
  s["distance_flown_m"] = dist_flown;
  s["plugin_faults"] = faults;
  s["plugin_fault_messages"] = fault_msgs;
  s["planner_done"] = planner_done;
  s["interrupted"] = interrupted;
  if (pvt->diagnostics) {
    const char* diag = pvt->diagnostics(planner.self());
    Json dj = diag ? Json::parse(diag, nullptr, false) : Json();
    if (!dj.is_discarded() && !dj.is_null()) s["planner"] = dj;
  }
  s["start_position"] = {start_pos[0], start_pos[1], start_pos[2]};
  s["start_yaw_deg"] = start_yaw;
  s["final_position"] = {x[0], x[1], x[2]};
  s["scans"] = sensing->scans();
  s["scans_saved"] = scans_saved;
  if (sc.unknown.within_m > 0)
    s["unknown_faces_mean"] =
        unknown_scans > 0 ? Json(unknown_faces_sum / static_cast<double>(unknown_scans)) : Json();
  s["monitor_exact_queries"] = ms.enabled ? Json(ms.exact_queries) : Json();
  s["world_triangles"] = sensing->triangles();
  const double cpu_total = process_cpu_s() - cpu_start;
  s["cpu_s"] = {{"physics", cpu_physics},
                {"lidar", sensing->cpu_lidar_s()},
                // the obstacle cloud's KD-trees over the kept scans (sensors.obstacles)
                {"obstacles", sensing->cpu_obstacles_s()},
                // mapping: the engine's queries of the planner's map, for coverage and for
                // sensors.obstacles.unknown (the planner's own map updates are inside planner)
                {"mapping", cpu_mapping},
                {"planner", cpu_planner},
                {"filters", cpu_filters},
                {"monitor", sensing->cpu_monitor_s()},
                {"io", cpu_io},
                {"total", cpu_total}};
  s["filter_call_us"] = {
      {"p50", num_or_null(percentile(filter_us, 0.5))},
      {"p99", num_or_null(percentile(filter_us, 0.99))},
      {"max",
       num_or_null(filter_us.empty() ? kNaN
                                     : *std::max_element(filter_us.begin(), filter_us.end()))}};
  write_file_atomic((work_dir / "summary.json").string(), s.dump(2) + "\n");

  // Replace any earlier folder of the same name, then move the finished one into place.
  fs::remove_all(final_dir, ec);
  fs::rename(work_dir, final_dir, ec);
  if (ec) throw RuntimeError(located(final_dir.string(), "", "cannot move run folder into place"));
  cleanup.armed = false;
  return {s, final_dir.string()};
}

}  // namespace cavern
