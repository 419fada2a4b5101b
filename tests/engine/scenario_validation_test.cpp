// Bad scenario files: each exits 2 with one line naming the file and the JSON pointer (or the
// line and column), and `run` leaves no run folder behind.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_util.hpp"

namespace cavern::test {
namespace {

using Json = nlohmann::json;

Json base_scenario() {
  return Json::parse(R"({
    "name": "t", "seed": 1, "duration_s": 0.5,
    "timing": {"physics_dt_s": 0.001, "control_dt_s": 0.01},
    "vehicle": {"plugin": "point_mass", "params": {}},
    "planner": {"plugin": "constant_velocity", "params": {"velocity_mps": [1, 0, 0]}},
    "filters": [{"plugin": "passthrough", "params": {}}]
  })");
}

struct BadCase {
  const char* name;
  std::string text;      // file contents
  std::string sets;      // extra CLI arguments
  std::string expected;  // after "<file>: "
  std::string patch;     // if not empty: a merge patch file's contents, applied with --patch
};

std::string with(const char* ptr, const Json& v) {
  Json j = base_scenario();
  j[Json::json_pointer(ptr)] = v;
  return j.dump();
}

std::string lidar_case() {
  Json j = base_scenario();
  j["world"] = {{"mesh", source_path("assets/worlds/wall.ply")}};
  j["sensors"] = {{"lidar", {{"channels", "x"}}}};
  return j.dump();
}

// The faces of unknown space with a LIDAR but a planner without a map.
std::string unknown_case() {
  Json j = base_scenario();
  j["world"] = {{"mesh", source_path("assets/worlds/wall.ply")}};
  j["sensors"] = {{"lidar", Json::object()}, {"obstacles", {{"unknown", {{"within_m", 4}}}}}};
  return j.dump();
}

// The occupied faces with a planner whose map only says known (the ABI 1.0 fixture).
std::string occupied_case() {
  Json j = Json::parse(unknown_case());
  j["plugin_path"] = {CAVERN_FIXTURE_DIR};
  j["planner"] = {{"plugin", "old_planner"}, {"params", Json::object()}};
  j["sensors"]["obstacles"]["unknown"]["occupied"] = true;
  return j.dump();
}

std::vector<BadCase> cases() {
  std::string deep(100000, '[');
  return {
      {"unknown_key", with("/bogus", 1), "", "/bogus: unknown key"},
      {"wrong_type", with("/duration_s", "ten"), "", "/duration_s: expected a positive number"},
      {"missing_mesh", with("/world", Json{{"mesh", "nope.ply"}}), "",
       "/world/mesh: mesh file not found"},
      {"negative_dt", with("/timing/physics_dt_s", -0.001), "",
       "/timing/physics_dt_s: expected a number in (0, 0.1]"},
      {"dt_not_multiple", with("/timing/control_dt_s", 0.0015), "",
       "/timing/control_dt_s: expected a whole multiple of physics_dt_s"},
      {"nan", R"({"name": "t", "duration_s": NaN})", "", "line 1, column 29: not valid JSON"},
      {"huge_number", R"({"name": "t", "duration_s": 1E400})", "",
       "line 1, column 29: number out of range (expected a finite double)"},
      {"deep_nesting", deep, "", "line 1, column 65: nesting deeper than 64 levels"},
      {"empty_file", "", "", "empty file"},
      {"not_json", "hello", "", "line 1, column 1: not valid JSON"},
      {"plugin_param", with("/filters/0/params", Json{{"x", 1}}), "",
       "/filters/0/params/x: unknown key"},
      {"plugin_param_type", with("/planner/params/velocity_mps", Json{1, "a", 3}), "",
       "/planner/params/velocity_mps/1: expected a number, got a string"},
      {"unknown_plugin", with("/vehicle/plugin", "nope"), "",
       "/vehicle/plugin: no vehicle plugin named 'nope'"},
      {"lidar_param", lidar_case(), "", "/sensors/lidar/channels: expected a number, got a string"},
      {"lidar_without_world", with("/sensors", Json{{"lidar", Json::object()}}), "",
       "/sensors/lidar: a LIDAR needs a world"},
      {"obstacle_index", with("/sensors", Json{{"obstacles", {{"index", "octree"}}}}), "",
       "/sensors/obstacles/index: expected \"windowed\" or \"single\""},
      {"unknown_without_lidar",
       with("/sensors", Json{{"obstacles", {{"unknown", {{"within_m", 4}}}}}}), "",
       "/sensors/obstacles/unknown: needs a LIDAR (sensors.lidar)"},
      {"unknown_without_map", unknown_case(), "",
       "/sensors/obstacles/unknown: needs a planner with a map (known()); planner "
       "constant_velocity has none"},
      {"unknown_filter_name",
       with("/sensors", Json{{"obstacles", {{"unknown", {{"filters", {"backup"}}}}}}}), "",
       "/sensors/obstacles/unknown/filters/0: expected the plugin name of one of the scenario's "
       "filters"},
      {"unknown_occupied_type",
       with("/sensors", Json{{"obstacles", {{"unknown", {{"occupied", 1}}}}}}), "",
       "/sensors/obstacles/unknown/occupied: expected true or false"},
      {"unknown_occupied_without_cell_state", occupied_case(), "",
       "/sensors/obstacles/unknown/occupied: needs a planner whose map tells free from occupied "
       "(cell_state()); planner old_planner has none"},
      {"unknown_cell", with("/sensors", Json{{"obstacles", {{"unknown", {{"cell_m", 0}}}}}}), "",
       "/sensors/obstacles/unknown/cell_m: expected a number of metres in [0.05, 1]"},
      {"set_override", base_scenario().dump(), "--set /duration_s=-5",
       "/duration_s: expected a positive number"},
      {"patch_param", base_scenario().dump(), "", "/filters/0/params/x: unknown key",
       R"({"filters": [{"plugin": "passthrough",
       "params": {"x": 1}}]})"},
      {"patch_and_set", base_scenario().dump(), "--set /seed=3",
       "/duration_s: expected a positive number", R"({"duration_s": -1})"},
      {"set_into_scalar", base_scenario().dump(), "--set /duration_s/x=1",
       "/duration_s/x: cannot set a key inside a non-object value"},
  };
}

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, ExitsTwoWithOneLineNamingFileAndPointer) {
  const BadCase& c = GetParam();
  TempDir dir;
  const std::string file = dir / "bad.json";
  write_text(file, c.text);
  // The pointer is into the document as patched, so the message names what patched it too.
  std::string args = c.sets, named = file;
  if (!c.patch.empty()) {
    write_text(dir / "patch.json", c.patch);
    args += " --patch '" + (dir / "patch.json") + "'";
    named += " with --patch " + (dir / "patch.json");
  }
  if (!c.sets.empty()) named += c.patch.empty() ? " with --set" : " and --set";
  for (const char* cmd : {"validate", "run"}) {
    SCOPED_TRACE(cmd);
    CliResult r = run_cavern(std::string(cmd) + " '" + file + "' " + args +
                             (std::string(cmd) == "run" ? " --out '" + (dir / "out") + "'" : ""));
    EXPECT_EQ(r.code, 2) << r.err;
    const std::string prefix = "cavern: error: " + named + ": " + c.expected;
    EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << "stderr: " << r.err << "\nexpected prefix: " << prefix;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << "a failed run must leave nothing behind";
  }
}

INSTANTIATE_TEST_SUITE_P(Table, BadScenario, ::testing::ValuesIn(cases()),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(Scenario, ValidFileValidates) {
  TempDir dir;
  write_text(dir / "ok.json", base_scenario().dump());
  CliResult r = run_cavern("validate '" + (dir / "ok.json") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
}

// The same planner and faces without the occupied option: its known() is all they need.
TEST(Scenario, UnknownFacesWorkWithAnOlderPlannerThatHasAMap) {
  TempDir dir;
  Json j = Json::parse(occupied_case());
  j["sensors"]["obstacles"]["unknown"].erase("occupied");
  write_text(dir / "ok.json", j.dump());
  CliResult r = run_cavern("validate '" + (dir / "ok.json") + "'");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(Scenario, MissingFileIsBadInput) {
  CliResult r = run_cavern("validate /nonexistent/x.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "cavern: error: /nonexistent/x.json: cannot open file\n");
}

TEST(Scenario, ResolvedScenarioRoundTrips) {
  // The resolved scenario written into a run folder validates and resolves to itself.
  TempDir dir;
  write_text(dir / "ok.json", base_scenario().dump());
  CliResult r = run_cavern("validate --print '" + (dir / "ok.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  std::string printed = r.out.substr(0, r.out.rfind('}') + 1);
  write_text(dir / "resolved.json", printed);
  CliResult r2 = run_cavern("validate --print '" + (dir / "resolved.json") + "'");
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(Json::parse(printed), Json::parse(r2.out.substr(0, r2.out.rfind('}') + 1)));
}

}  // namespace
}  // namespace cavern::test
