// End-to-end runs through the `cavern` command: outputs, determinism, bounds, plugin faults.
#include <gtest/gtest.h>

#include <array>
#include <map>
#include <nlohmann/json.hpp>

#include "campaign/campaign.hpp"
#include "core/random.hpp"
#include "test_util.hpp"

namespace cavern::test {
namespace {

using Json = nlohmann::json;

const std::vector<std::string> kSummaryKeys = {"scenario",
                                               "variant",
                                               "seed",
                                               "cavern_version",
                                               "sim_time_s",
                                               "wall_time_s",
                                               "rtf",
                                               "collided",
                                               "collisions",
                                               "first_collision_t",
                                               "min_clearance_m",
                                               "min_cloud_distance_m",
                                               "min_barrier",
                                               "barrier_negative_share",
                                               "barrier_change_m",
                                               "mean_desired_speed_mps",
                                               "mean_speed_mps",
                                               "max_speed_mps",
                                               "intervention_mean",
                                               "coverage",
                                               "explored_time_s",
                                               "distance_flown_m",
                                               "plugin_faults",
                                               "interrupted",
                                               "outside_cave_s",
                                               "first_outside_cave_t",
                                               "cpu_s",
                                               "filter_call_us"};

Json read_json(const std::string& path) { return Json::parse(read_text(path)); }

// The columns of a CSV file by header name.
std::map<std::string, std::vector<double>> read_csv(const std::string& path) {
  std::istringstream in(read_text(path));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    size_t i = 0;
    for (std::string c; std::getline(ls, c, ',') && i < names.size(); ++i)
      cols[names[i]].push_back(std::strtod(c.c_str(), nullptr));
  }
  return cols;
}

Json point_mass_scenario() {
  return Json::parse(R"({
    "name": "pm", "seed": 3, "duration_s": 20,
    "vehicle": {"plugin": "point_mass", "params": {}},
    "planner": {"plugin": "constant_velocity", "params": {"velocity_mps": [1, 0.5, 0]}},
    "filters": [{"plugin": "passthrough", "params": {}}],
    "uncertainty": {"estimate_bound": {"position_m": 0.05, "velocity_mps": 0.05},
                    "disturbance": {"model": "bounded_random", "max_force_n": 1.0,
                                    "correlation_s": 0.5}}
  })");
}

CliResult run_json(const TempDir& dir, const Json& sc, const std::string& out,
                   const std::string& extra = "") {
  const std::string file = dir / (out + ".json");
  write_text(file, sc.dump(2));
  return run_cavern("run --quiet '" + file + "' --out '" + (dir / out) + "' " + extra);
}

TEST(Run, HoverScenarioWritesEveryDesignKey) {
  TempDir dir;
  CliResult r = run_cavern("run --quiet '" + source_path("scenarios/hover.json") + "' --out '" +
                           (dir / "hover") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  Json s = read_json(dir / "hover/summary.json");
  for (const auto& k : kSummaryKeys) EXPECT_TRUE(s.contains(k)) << "missing summary key " << k;
  for (const char* k :
       {"physics", "lidar", "obstacles", "mapping", "planner", "filters", "monitor", "io"})
    EXPECT_TRUE(s["cpu_s"].contains(k)) << k;
  for (const char* k : {"p50", "p99", "max"}) EXPECT_TRUE(s["filter_call_us"].contains(k)) << k;
  EXPECT_EQ(s["scenario"], "hover");
  EXPECT_NEAR(s["sim_time_s"].get<double>(), 10.0, 1e-9);
  EXPECT_LT(s["max_speed_mps"].get<double>(), 0.05) << "hover with the disturbance off";
  EXPECT_TRUE(fs::exists(dir / "hover/timeseries.csv"));
  EXPECT_TRUE(fs::exists(dir / "hover/scenario.json"));
  // The resolved scenario is complete: it names every section with its effective values.
  Json resolved = read_json(dir / "hover/scenario.json");
  for (const char* k :
       {"timing", "vehicle", "planner", "filters", "backup", "uncertainty", "stop", "output"})
    EXPECT_TRUE(resolved.contains(k)) << k;
  // No temporary or partial file is left anywhere.
  for (const auto& e : fs::recursive_directory_iterator(dir.path()))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(Run, WaypointSquareAtThreeMetresPerSecond) {
  TempDir dir;
  CliResult r = run_cavern("run --quiet '" + source_path("scenarios/waypoints_quadrotor.json") +
                           "' --out '" + (dir / "wp") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  Json s = read_json(dir / "wp/summary.json");
  ASSERT_TRUE(s.contains("planner"));
  EXPECT_EQ(s["planner"]["reached"], s["planner"]["total"]);
  EXPECT_GE(s["planner"]["total"].get<int>(), 4);
  for (double e : s["planner"]["reach_errors_m"]) EXPECT_LE(e, 0.5);
  EXPECT_GT(s["max_speed_mps"].get<double>(), 2.5);
  EXPECT_LT(s["max_speed_mps"].get<double>(), 3.6);
  EXPECT_TRUE(s["planner_done"].get<bool>());
}

// waypoints' start_s: the vehicle hovers until then, so the first waypoint is reached that
// much later (give or take the drift of its hover under the scenario's 0.5 N random force).
TEST(Run, WaypointsStartLate) {
  TempDir dir;
  const std::string scen = source_path("scenarios/waypoints_quadrotor.json");
  double first[2] = {0, 0};
  for (int late = 0; late < 2; ++late) {
    const std::string out = dir / (late ? "late" : "now");
    CliResult r =
        run_cavern("run --quiet '" + scen + "' --set /duration_s=10" +
                   (late ? " --set /planner/params/start_s=1.5" : "") + " --out '" + out + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    Json s = read_json(out + "/summary.json");
    ASSERT_GE(s["planner"]["reach_times_s"].size(), 1u);
    first[late] = s["planner"]["reach_times_s"][0].get<double>();
  }
  EXPECT_NEAR(first[1] - first[0], 1.5, 0.1);
}

TEST(Run, SameSeedGivesIdenticalBytes) {
  TempDir dir;
  Json sc = point_mass_scenario();
  sc["duration_s"] = 5;
  ASSERT_EQ(run_json(dir, sc, "a").code, 0);
  ASSERT_EQ(run_json(dir, sc, "b", "--threads 1").code, 0);
  for (const char* f : {"timeseries.csv", "scenario.json"})
    EXPECT_EQ(read_text(dir / "a/" + f), read_text(dir / "b/" + f)) << f;
  Json sa = read_json(dir / "a/summary.json"), sb = read_json(dir / "b/summary.json");
  for (const char* k : {"wall_time_s", "rtf", "cpu_s", "filter_call_us"}) {
    sa.erase(k);
    sb.erase(k);
  }
  EXPECT_EQ(sa.dump(), sb.dump());
}

// SIGINT ends a run early with its outputs written (what a long paper-cave run needs); without
// the handler the process dies and leaves only <out>.partial-<pid>.
TEST(Run, SigintKeepsTheOutputsOfWhatWasSimulated) {
  TempDir dir;
  Json sc = point_mass_scenario();
  sc["duration_s"] = 1e6;  // far longer than the signal's delay at any speed
  const std::string file = dir / "long.json";
  write_text(file, sc.dump(2));
  // The signal is sent once the run folder is being built (the handler is installed by
  // then), so a slow start on a loaded machine cannot make it arrive too early.
  const std::string out = dir / "long", err = dir / "err";
  const std::string cmd = "'" + std::string(CAVERN_BIN) + "' run --quiet '" + file + "' --out '" +
                          out + "' 2>'" + err + "' </dev/null & p=$!; i=0; " +
                          "while [ $i -lt 1200 ] && ! ls -d '" + out +
                          "'.partial-* >/dev/null 2>&1; do sleep 0.05; i=$((i+1)); done; " +
                          "sleep 0.3; kill -INT $p; wait $p";
  const int status = std::system(cmd.c_str());  // /bin/sh -c
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_text(err);
  ASSERT_EQ(r.code, 130) << r.err;
  EXPECT_NE(r.err.find("interrupted at t ="), std::string::npos) << r.err;
  Json s = read_json(dir / "long/summary.json");
  EXPECT_TRUE(s["interrupted"].get<bool>());
  const double t = s["sim_time_s"].get<double>();
  EXPECT_GT(t, 0.0);
  EXPECT_LT(t, 1e6);
  auto ts = read_csv(dir / "long/timeseries.csv");
  ASSERT_FALSE(ts["t"].empty());
  EXPECT_LE(ts["t"].back(), t + 1e-9);
  EXPECT_GT(ts["t"].back(), t - 0.2) << "the timeseries covers the simulated time";
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
}

// Without contact physics a vehicle that hits the ceiling passes through it and flies on
// outside the cave; the summary says when and for how long (hovering inside: never).
TEST(Run, FlyingUpThroughTheCeilingIsCountedAsOutsideTheCave) {
  TempDir dir;
  for (double vz : {0.0, 1.0}) {
    Json sc = point_mass_scenario();
    sc["duration_s"] = 8;
    sc["world"] = {{"cave", {{"preset", "small"}, {"seed", 1}}}};
    sc["planner"]["params"]["velocity_mps"] = {0, 0, vz};
    sc["uncertainty"]["disturbance"]["max_force_n"] = 0.0;
    const std::string out = vz > 0 ? "up" : "hover";
    ASSERT_EQ(run_json(dir, sc, out).code, 0) << out;
    Json s = read_json(dir / (out + "/summary.json"));
    if (vz == 0) {
      EXPECT_FALSE(s["collided"].get<bool>());
      EXPECT_EQ(s["outside_cave_s"].get<double>(), 0.0);
      EXPECT_TRUE(s["first_outside_cave_t"].is_null());
    } else {
      EXPECT_TRUE(s["collided"].get<bool>());
      ASSERT_TRUE(s["first_outside_cave_t"].is_number()) << s.dump();
      const double t_out = s["first_outside_cave_t"].get<double>();
      EXPECT_GT(t_out, s["first_collision_t"].get<double>());
      EXPECT_LT(t_out, 6.0);
      EXPECT_NEAR(s["outside_cave_s"].get<double>(), 8.0 - t_out + 1.0, 1e-6);
    }
  }
  // No world, no ground truth: null.
  TempDir d2;
  Json sc = point_mass_scenario();
  sc["duration_s"] = 2;
  ASSERT_EQ(run_json(d2, sc, "none").code, 0);
  EXPECT_TRUE(read_json(d2 / "none/summary.json")["outside_cave_s"].is_null());
}

// output.log_state appends the plant's whole true state under the vehicle's state names; the
// position and velocity columns are the same state, so they agree to the digit.
TEST(Run, LogStateAppendsTheWholeStateByName) {
  TempDir dir;
  Json sc = point_mass_scenario();
  sc["duration_s"] = 2;
  ASSERT_EQ(run_json(dir, sc, "plain").code, 0);
  sc["output"] = {{"log_state", true}};
  ASSERT_EQ(run_json(dir, sc, "state").code, 0);
  auto plain = read_csv(dir / "plain/timeseries.csv"), st = read_csv(dir / "state/timeseries.csv");
  for (const auto& [name, col] : plain) EXPECT_EQ(name.rfind("state.", 0), std::string::npos);
  for (const char* k : {"x", "y", "z", "vx", "vy", "vz"}) {
    ASSERT_TRUE(st.count(std::string("state.") + k)) << k;
    EXPECT_EQ(st[std::string("state.") + k], st[k]) << k;
    EXPECT_EQ(st[k], plain[k]) << "logging the state does not change the run: " << k;
  }
}

// output.scans_from_s: the scans of a 10 Hz LIDAR before that time are not saved, the others
// are, under their scan numbers (wall_dash, 1 s: a revolution takes 0.1 s, so scans 0..8
// arrive at t = 0.1, 0.2, ... 0.9 s).
TEST(Run, ScansFromLeavesOutTheEarlierScans) {
  TempDir dir;
  ASSERT_EQ(
      run_cavern("run '" + source_path("scenarios/wall_dash.json") + "' --out '" + (dir / "r") +
                 "' --set /duration_s=1 --set /output/scan_every=1"
                 " --set /output/scans_from_s=0.55 --quiet")
          .code,
      0);
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir / "r/scans"))
    names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"scan_000005.ply", "scan_000006.ply", "scan_000007.ply",
                                          "scan_000008.ply"}));
}

// barrier_negative_share: the share of control ticks with h_T < 0 (the timeseries logs every
// tick at 100 Hz), null without a filter that reports h_T. wall_dash's first second behind the
// robust backup: h_T goes below 0 once the pitched fan has put the floor in the cloud.
TEST(Run, BarrierNegativeShareCountsTheTicksBelowZero) {
  TempDir dir;
  const std::string sc = source_path("scenarios/wall_dash.json");
  const std::string common = " --set /duration_s=1 --set /output/log_rate_hz=100 --quiet";
  ASSERT_EQ(run_cavern("run '" + sc + "' --out '" + (dir / "pass") + "'" + common).code, 0);
  EXPECT_TRUE(read_json(dir / "pass/summary.json")["barrier_negative_share"].is_null());
  ASSERT_EQ(run_cavern("run '" + sc + "' --out '" + (dir / "robust") + "'" + common +
                       R"( --set '/filters=[{"plugin":"backup","params":{"robust":true}}]')")
                .code,
            0);
  Json s = read_json(dir / "robust/summary.json");
  auto ts = read_csv(dir / "robust/timeseries.csv");
  size_t finite = 0, negative = 0;
  for (double h : ts["h_T"])
    if (std::isfinite(h)) {
      ++finite;
      if (h < 0) ++negative;
    }
  ASSERT_EQ(finite, 100u);
  EXPECT_GT(negative, 0u);
  EXPECT_LT(negative, finite);
  EXPECT_DOUBLE_EQ(s["barrier_negative_share"].get<double>(),
                   static_cast<double>(negative) / static_cast<double>(finite));
}

// barrier_change_m: each change of h_T between consecutive ticks goes to one cause (scan: a
// scan arrived; backup: the previous tick's lambda was 0; blend: otherwise), recomputed here
// from the 100 Hz timeseries. The 10 Hz LIDAR's scans land at the ticks t = 0.1 k. On
// wall_dash behind the robust backup the one entry below 0 comes with a scan: the one that
// puts the floor in the cloud once the vehicle pitches to brake.
TEST(Run, BarrierChangeSplitsTheLossOfHTByCause) {
  TempDir dir;
  ASSERT_EQ(run_cavern("run '" + source_path("scenarios/wall_dash.json") + "' --out '" +
                       (dir / "robust") +
                       "' --set /duration_s=1 --set /output/log_rate_hz=100 --quiet"
                       R"( --set '/filters=[{"plugin":"backup","params":{"robust":true}}]')")
                .code,
            0);
  const Json s = read_json(dir / "robust/summary.json");
  auto ts = read_csv(dir / "robust/timeseries.csv");
  const Json& b = s["barrier_change_m"];
  ASSERT_TRUE(b.is_object());
  const std::vector<double>&t = ts["t"], &h = ts["h_T"], &lam = ts["lambda"];
  ASSERT_EQ(h.size(), 100u);
  std::map<std::string, std::array<double, 4>> want;  // ticks, loss, gain, entries
  for (size_t i = 1; i < h.size(); ++i) {
    const double a = std::min(h[i - 1], 1.0), c = std::min(h[i], 1.0);
    const bool scan = std::lround(t[i] * 100) % 10 == 0;
    auto& w = want[scan ? "scan" : (lam[i - 1] == 0.0 ? "backup" : "blend")];
    w[0] += 1;
    w[c < a ? 1 : 2] += std::abs(c - a);
    if (a >= 0 && c < 0) w[3] += 1;
  }
  double net = 0;
  for (const char* cause : {"scan", "blend", "backup"}) {
    SCOPED_TRACE(cause);
    const Json& g = b[cause];
    const auto& w = want[cause];
    EXPECT_EQ(g["ticks"].get<double>(), w[0]);
    EXPECT_NEAR(g["loss"].get<double>(), w[1], 1e-9);
    EXPECT_NEAR(g["gain"].get<double>(), w[2], 1e-9);
    EXPECT_EQ(g["entries"].get<double>(), w[3]);
    net += g["gain"].get<double>() - g["loss"].get<double>();
  }
  EXPECT_EQ(b["scan"]["ticks"].get<long>(), s["scans"].get<long>());
  EXPECT_NEAR(net, std::min(h.back(), 1.0) - std::min(h.front(), 1.0), 1e-9);
  EXPECT_GT(b["blend"]["ticks"].get<long>(), 0);
  EXPECT_GT(b["backup"]["ticks"].get<long>(), 0);
  EXPECT_EQ(b["scan"]["entries"].get<long>(), 1);
  EXPECT_EQ(b["blend"]["entries"].get<long>() + b["backup"]["entries"].get<long>(), 0);
}

// sensors.obstacles.unknown: the faces reach the filters that are named, and nothing else
// (the planner and the metrics keep the sensed cloud).
TEST(Run, UnknownFacesReachTheNamedFiltersAndNotTheMetrics) {
  TempDir dir;
  const std::string sc = source_path("scenarios/small_cave_explore.json");
  const std::string common = " --set /duration_s=1.5 --quiet";
  const std::string chain =
      R"( --set '/filters=[{"plugin":"passthrough","params":{}},{"plugin":"backup","params":{"robust":false}}]')";
  auto run = [&](const std::string& out, const std::string& faces, const std::string& more = "") {
    ASSERT_EQ(run_cavern("run '" + sc + "' --out '" + (dir / out) + "'" + common + chain + more +
                         (faces.empty() ? "" : " --set '/sensors/obstacles/unknown=" + faces + "'"))
                  .code,
              0);
  };
  run("sensed", "");
  run("all", R"({"within_m":4})");
  run("passthrough_only", R"({"within_m":4,"filters":["passthrough"]})");
  // the cloud of the last scan alone, so that walls the map holds leave it (by 2.8 s)
  const std::string last_scan = " --set /sensors/obstacles/keep_scans=1 --set /duration_s=4";
  run("all_last_scan", R"({"within_m":4})", last_scan);
  run("occupied", R"({"within_m":4,"occupied":true})", last_scan);
  const std::string sensed = read_text(dir / "sensed/timeseries.csv");
  // The backup filter that does not see them behaves as without them, whatever the others see.
  EXPECT_EQ(read_text(dir / "passthrough_only/timeseries.csv"), sensed);
  // The one that sees them reports other barriers.
  auto a = read_csv(dir / "sensed/timeseries.csv"), b = read_csv(dir / "all/timeseries.csv");
  ASSERT_EQ(a["h_T"].size(), b["h_T"].size());
  EXPECT_NE(a["h_T"], b["h_T"]);
  Json with = read_json(dir / "all/summary.json");
  EXPECT_GT(with["unknown_faces_mean"].get<double>(), 100.0);
  EXPECT_FALSE(read_json(dir / "sensed/summary.json").contains("unknown_faces_mean"));
  EXPECT_EQ(read_json(dir / "all/scenario.json")["sensors"]["obstacles"]["unknown"]["within_m"], 4);
  EXPECT_FALSE(
      read_json(dir / "all/scenario.json")["sensors"]["obstacles"]["unknown"].contains("occupied"));
  // With the map's occupied cells that the cloud has lost: more points, other barriers.
  Json occ = read_json(dir / "occupied/summary.json");
  Json last = read_json(dir / "all_last_scan/summary.json");
  EXPECT_GT(occ["unknown_faces_mean"].get<double>(), last["unknown_faces_mean"].get<double>());
  auto c = read_csv(dir / "occupied/timeseries.csv"),
       d = read_csv(dir / "all_last_scan/timeseries.csv");
  ASSERT_EQ(c["h_T"].size(), d["h_T"].size());
  EXPECT_NE(c["h_T"], d["h_T"]);
  EXPECT_EQ(
      read_json(dir / "occupied/scenario.json")["sensors"]["obstacles"]["unknown"]["occupied"],
      true);
}

// constant_velocity_mapped flies constant_velocity's command and maps every scan: without
// unknown space the run is the same as constant_velocity's (every timeseries column but
// coverage, which only a map gives); its map is saved as map.bt, reported in summary.json and
// reaches the filters through sensors.obstacles.unknown.
TEST(Run, ConstantVelocityMappedFliesTheSameCommandAndMapsTheWall) {
  TempDir dir;
  const std::string sc = source_path("scenarios/wall_dash.json");
  const std::string common =
      " --set /duration_s=1.2 --quiet"
      R"( --set '/filters=[{"plugin":"backup","params":{"robust":false}}]')";
  auto run = [&](const std::string& out, const std::string& more) {
    ASSERT_EQ(run_cavern("run '" + sc + "' --out '" + (dir / out) + "'" + common + more).code, 0);
  };
  run("plain", "");
  const std::string mapped = " --set /planner/plugin=constant_velocity_mapped";
  run("mapped", mapped);
  run("mapped_unknown",
      mapped + R"( --set '/sensors/obstacles/unknown={"within_m":4,"occupied":true}')");
  auto plain = read_csv(dir / "plain/timeseries.csv");
  auto a = read_csv(dir / "mapped/timeseries.csv");
  ASSERT_EQ(plain.size(), a.size());
  for (const auto& [name, col] : plain) {
    if (name == "coverage") continue;
    EXPECT_EQ(a[name].size(), col.size()) << name;
    for (size_t i = 0; i < col.size() && i < a[name].size(); ++i)
      if (!(std::isnan(col[i]) && std::isnan(a[name][i]))) {
        EXPECT_EQ(a[name][i], col[i]) << name << " row " << i;
        if (a[name][i] != col[i]) break;
      }
  }
  EXPECT_GT(a["coverage"].back(), 0.1);
  EXPECT_FALSE(fs::exists(dir / "plain/map.bt"));
  EXPECT_TRUE(fs::exists(dir / "mapped/map.bt"));
  Json s = read_json(dir / "mapped/summary.json");
  // coverage_map.csv: the same coverage, counted by column, stamped within the run
  EXPECT_FALSE(fs::exists(dir / "plain/coverage_map.csv"));
  auto cm = read_csv(dir / "mapped/coverage_map.csv");
  ASSERT_FALSE(cm["x"].empty());
  double free = 0, known = 0;
  size_t stamped = 0, complete = 0;
  for (size_t i = 0; i < cm["x"].size(); ++i) {
    free += cm["free"][i];
    known += cm["known"][i];
    EXPECT_EQ(cm["known"][i] > 0, !std::isnan(cm["t_first"][i])) << "row " << i;
    EXPECT_EQ(cm["known"][i] == cm["free"][i], !std::isnan(cm["t_all"][i])) << "row " << i;
    if (cm["known"][i] > 0) {
      ++stamped;
      EXPECT_GT(cm["t_first"][i], 0.0);
      EXPECT_LE(cm["t_first"][i], 1.2 + 1e-9);
    }
    if (cm["known"][i] == cm["free"][i]) {
      ++complete;
      EXPECT_GE(cm["t_all"][i], cm["t_first"][i]);
    }
  }
  EXPECT_GT(stamped, 0u);
  EXPECT_GT(complete, 0u);
  EXPECT_LT(complete, cm["x"].size());
  EXPECT_NEAR(known / free, s["coverage"].get<double>(), 1e-12);
  run("mapped_1", mapped + " --threads 1");  // byte for byte whatever the thread count
  EXPECT_EQ(read_text(dir / "mapped/coverage_map.csv"),
            read_text(dir / "mapped_1/coverage_map.csv"));
  EXPECT_GE(s["planner"]["mapping"]["scans"].get<int>(), 10);
  EXPECT_GT(s["planner"]["map"]["nodes"].get<int>(), 1000);
  Json u = read_json(dir / "mapped_unknown/summary.json");
  EXPECT_GT(u["unknown_faces_mean"].get<double>(), 100.0);
  auto b = read_csv(dir / "mapped_unknown/timeseries.csv");
  ASSERT_EQ(a["h_T"].size(), b["h_T"].size());
  EXPECT_NE(a["h_T"], b["h_T"]);
}

TEST(Run, AnotherSeedChangesTheDisturbance) {
  TempDir dir;
  Json sc = point_mass_scenario();
  sc["duration_s"] = 3;
  ASSERT_EQ(run_json(dir, sc, "a").code, 0);
  ASSERT_EQ(run_json(dir, sc, "b", "--seed 4").code, 0);
  auto a = read_csv(dir / "a/timeseries.csv"), b = read_csv(dir / "b/timeseries.csv");
  ASSERT_EQ(a["dist_x"].size(), b["dist_x"].size());
  EXPECT_NE(a["dist_x"], b["dist_x"]);
}

TEST(Run, DisturbanceStaysInsideItsBoundOverALongRun) {
  TempDir dir;
  Json sc = point_mass_scenario();
  sc["duration_s"] = 300;
  sc["output"] = {{"log_rate_hz", 1000}};
  sc["uncertainty"]["disturbance"]["correlation_s"] = 0.05;  // many excursions to the bound
  ASSERT_EQ(run_json(dir, sc, "long").code, 0);
  auto c = read_csv(dir / "long/timeseries.csv");
  double peak = 0;
  for (const char* k : {"dist_x", "dist_y", "dist_z"})
    for (double v : c[k]) {
      EXPECT_LE(std::fabs(v), 1.0);
      peak = std::max(peak, std::fabs(v));
    }
  EXPECT_GT(peak, 0.9) << "the process should explore its whole range";
}

TEST(BoundedProcess, NeverLeavesItsBound) {
  Rng rng(7);
  BoundedProcess p(0.05, 0.01, 0.01);
  double peak = 0;
  for (int i = 0; i < 1000000; ++i) {
    double v = p.step(rng);
    ASSERT_LE(std::fabs(v), 0.05);
    peak = std::max(peak, std::fabs(v));
  }
  EXPECT_GT(peak, 0.049);
}

TEST(Rng, StreamsAreIndependentOfEachOther) {
  // Each source has its own stream: drawing from one does not shift another.
  Rng a1(stream_seed(1, "disturbance")), b1(stream_seed(1, "estimate"));
  Rng a2(stream_seed(1, "disturbance"));
  for (int i = 0; i < 100; ++i) b1.next();
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a1.next(), a2.next());
}

struct FaultCase {
  const char* fixture;
  const char* message;
};
class FilterFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(FilterFault, IsCountedAndFallsBackToTheBackup) {
  TempDir dir;
  Json sc = point_mass_scenario();
  sc["duration_s"] = 2;
  sc["plugin_path"] = {CAVERN_FIXTURE_DIR};
  sc["filters"] = {{{"plugin", GetParam().fixture}, {"params", {{"after_s", 1.0}}}}};
  CliResult r = run_json(dir, sc, "f");
  ASSERT_EQ(r.code, 0) << r.err;
  Json s = read_json(dir / "f/summary.json");
  EXPECT_EQ(s["plugin_faults"].get<int>(), 100) << "every control tick after 1 s";
  EXPECT_NE(s["plugin_fault_messages"][0].get<std::string>().find(GetParam().message),
            std::string::npos)
      << s["plugin_fault_messages"][0];
  // The backup (stop and hover) took over: the vehicle slows down.
  auto c = read_csv(dir / "f/timeseries.csv");
  EXPECT_LT(c["speed"].back(), 0.3);
  EXPECT_EQ(c["vsafe_speed"].back(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, FilterFault,
                         ::testing::Values(FaultCase{"filter_nan", "non-finite output"},
                                           FaultCase{"filter_throws", "fixture failure"}),
                         [](const auto& p) { return std::string(p.param.fixture); });

TEST(Plugins, CommandListsTheShippedPluginsWithParams) {
  CliResult r = run_cavern("plugins --json");
  ASSERT_EQ(r.code, 0) << r.err;
  Json j = Json::parse(r.out);
  std::set<std::string> names;
  for (const auto& p : j["plugins"]) {
    names.insert(p["kind"].get<std::string>() + "/" + p["name"].get<std::string>());
    EXPECT_TRUE(p["params"].is_array());
    for (const auto& e : p["params"])
      for (const char* k : {"key", "type", "unit", "default", "required", "doc"})
        EXPECT_TRUE(e.contains(k)) << p["name"] << " param lacks " << k;
  }
  for (const char* want : {"vehicle/quadrotor16", "vehicle/point_mass", "backup/stop_hover",
                           "planner/constant_velocity", "planner/waypoints", "filter/passthrough"})
    EXPECT_TRUE(names.count(want)) << want;
  EXPECT_TRUE(j["rejected"].empty()) << j["rejected"];
}

}  // namespace
}  // namespace cavern::test

namespace cavern::test {
namespace {

// Every shipped scenario validates (plugins created, params checked) and every shipped
// campaign loads (each variant patched onto each of its scenarios validates).
TEST(Shipped, ScenariosValidate) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(source_path("scenarios"))) {
    if (e.path().extension() != ".json") continue;
    ++n;
    CliResult r = run_cavern("validate '" + e.path().string() + "'");
    EXPECT_EQ(r.code, 0) << e.path() << ": " << r.err;
  }
  EXPECT_GE(n, 10);
}

TEST(Shipped, CampaignsLoad) {
  for (const auto& e : fs::directory_iterator(source_path("scenarios/campaigns"))) {
    if (e.path().extension() != ".json") continue;
    EXPECT_NO_THROW({
      Campaign c = load_campaign(e.path().string());
      EXPECT_FALSE(c.runs.empty());
    }) << e.path();
  }
}

}  // namespace
}  // namespace cavern::test
