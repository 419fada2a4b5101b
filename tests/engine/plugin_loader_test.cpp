// The handshake through the real dlopen path, with deliberately broken fixture libraries.
#include <gtest/gtest.h>

#include <cavern/sdk.hpp>
#include <sstream>

#include "core/errors.hpp"
#include "core/plugins.hpp"
#include "test_util.hpp"

namespace cavern {
namespace {

std::string fixture(const std::string& name) {
  return std::string(CAVERN_FIXTURE_DIR) + "/" + name + ".so";
}

struct Rejection {
  const char* fixture;
  const char* expected;  // substring of the reason
};

class RejectTest : public ::testing::TestWithParam<Rejection> {};

TEST_P(RejectTest, ReasonNamesFileAndWhatDiffered) {
  std::string why;
  auto lib = open_plugin(fixture(GetParam().fixture), &why);
  EXPECT_FALSE(lib.has_value());
  EXPECT_NE(why.find(fixture(GetParam().fixture) + ": "), std::string::npos) << why;
  EXPECT_NE(why.find(GetParam().expected), std::string::npos) << why;
  EXPECT_EQ(why.find('\n'), std::string::npos) << "one line: " << why;
}

INSTANTIATE_TEST_SUITE_P(Fixtures, RejectTest,
                         ::testing::Values(Rejection{"bad_abi", "ABI version 99, expected 1"},
                                           Rejection{"bad_size", "descriptor size"},
                                           Rejection{"bad_kind", "unknown plugin kind 9"},
                                           Rejection{"no_name", "descriptor has no name"},
                                           Rejection{"bad_vtable", "filter vtable size"},
                                           Rejection{"bad_vehicle_size", "vehicle vtable size"},
                                           Rejection{"bad_backup_size", "backup vtable size"},
                                           Rejection{"null_descriptor", "returned no descriptor"},
                                           Rejection{"no_entry",
                                                     "no entry symbol 'cavern_plugin_entry'"},
                                           Rejection{"garbage", "cannot load"},
                                           Rejection{"does_not_exist", "cannot load"}),
                         [](const auto& p) { return std::string(p.param.fixture); });

TEST(PluginLoader, AcceptsAWellFormedLibrary) {
  std::string why;
  auto lib = open_plugin(fixture("good_raw"), &why);
  ASSERT_TRUE(lib.has_value()) << why;
  EXPECT_EQ(lib->name(), "good_raw");
  EXPECT_EQ(lib->kind(), CAVERN_KIND_FILTER);
}

// An older-ABI fixture vehicle (a 6-state double integrator): loaded (the library must be
// accepted as a vehicle) and instantiated; the instance keeps the library mapped.
PluginInstance load_fixture_vehicle(const std::string& name) {
  std::string why;
  auto lib = open_plugin(fixture(name), &why);
  EXPECT_TRUE(lib.has_value()) << why;
  if (lib) {
    EXPECT_EQ(lib->kind(), CAVERN_KIND_VEHICLE);
  }
  PluginRegistry reg({CAVERN_FIXTURE_DIR});
  return reg.create(CAVERN_KIND_VEHICLE, name, Json::object(), nullptr, "s.json", "/vehicle");
}
const cavern_interval fixture_box[6] = {{0, 1}, {2, 3}, {4, 5}, {-1, 1}, {-2, 2}, {-3, 3}};
const cavern_interval fixture_force[3] = {};
const double fixture_u[4] = {0.5, 0.25, 0.125, 0};

// A vehicle built before dynamics_interval_component was appended to the vtable: accepted,
// and the SDK's VehicleRef treats the member as absent (it does not read past vtable_size)
// and falls back to the whole interval f.
TEST(PluginLoader, AcceptsAnOlderVehicleVtableWithoutTheAppendedMembers) {
  PluginInstance inst = load_fixture_vehicle("old_vehicle");
  const auto* vt = inst.vtable<cavern_vehicle_vtable>();
  EXPECT_EQ(vt->vtable_size, CAVERN_VEHICLE_VTABLE_SIZE_1_0);
  EXPECT_FALSE(CAVERN_VTABLE_HAS(vt, cavern_vehicle_vtable, dynamics_interval_component));
  VehicleRef v(cavern_vehicle_ref{inst.self(), vt});
  EXPECT_FALSE(v.has_dynamics_interval_component());
  EXPECT_FALSE(v.has_scalar_component_step());
  const cavern_interval* x = fixture_box;
  const cavern_interval* d = fixture_force;
  const double* u = fixture_u;
  cavern_interval c{};
  v.dynamics_interval_component(1, x, u, d, &c);  // = x[4]
  EXPECT_EQ(c.lo, -2);
  EXPECT_EQ(c.hi, 2);
  v.dynamics_interval_component(5, x, u, d, &c);  // = u[2]
  EXPECT_EQ(c.lo, 0.125);
  EXPECT_EQ(c.hi, 0.125);
  EXPECT_THROW(v.dynamics_interval_component(6, x, u, d, &c), PluginCallError);
}

// A backup built before velocity_near was appended: accepted, and BackupRef calls its
// velocity() whatever cloud it is handed.
TEST(PluginLoader, AcceptsAnOlderBackupVtableWithoutVelocityNear) {
  std::string why;
  auto lib = open_plugin(fixture("old_backup"), &why);
  ASSERT_TRUE(lib.has_value()) << why;
  EXPECT_EQ(lib->kind(), CAVERN_KIND_BACKUP);
  PluginRegistry reg({CAVERN_FIXTURE_DIR});
  PluginInstance inst =
      reg.create(CAVERN_KIND_BACKUP, "old_backup", Json::object(), nullptr, "s.json", "/backup");
  const auto* vt = inst.vtable<cavern_backup_vtable>();
  EXPECT_EQ(vt->vtable_size, CAVERN_BACKUP_VTABLE_SIZE_1_0);
  EXPECT_FALSE(CAVERN_VTABLE_HAS(vt, cavern_backup_vtable, velocity_near));
  const BackupRef b(cavern_backup_ref{inst.self(), vt});
  EXPECT_FALSE(b.uses_obstacles());
  const double pt[3] = {0, 0, 0};
  cavern_obstacles cloud{};
  cloud.count = 1;
  cloud.points = pt;
  cavern_kinematics k{};
  double v[4] = {};
  b.velocity(k, v, &cloud);
  EXPECT_EQ(v[0], 0.5);
  EXPECT_EQ(v[1], 0.0);
}

// A planner built before cell_state was appended: accepted, with cell_state absent.
TEST(PluginLoader, AcceptsAnOlderPlannerVtableWithoutCellState) {
  std::string why;
  auto lib = open_plugin(fixture("old_planner"), &why);
  ASSERT_TRUE(lib.has_value()) << why;
  EXPECT_EQ(lib->kind(), CAVERN_KIND_PLANNER);
  PluginRegistry reg({CAVERN_FIXTURE_DIR});
  PluginInstance inst =
      reg.create(CAVERN_KIND_PLANNER, "old_planner", Json::object(), nullptr, "s.json", "/planner");
  const auto* vt = inst.vtable<cavern_planner_vtable>();
  EXPECT_EQ(vt->vtable_size, CAVERN_PLANNER_VTABLE_SIZE_1_0);
  EXPECT_FALSE(CAVERN_VTABLE_HAS(vt, cavern_planner_vtable, cell_state));
  ASSERT_NE(vt->known, nullptr);
}

// A vehicle of ABI 1.1: dynamics_interval_component but not scalar_component_step.
TEST(PluginLoader, AcceptsTheVehicleVtableOf1_1WithTheComponentHookOnly) {
  PluginInstance inst = load_fixture_vehicle("vehicle_1_1");
  const auto* vt = inst.vtable<cavern_vehicle_vtable>();
  EXPECT_EQ(vt->vtable_size, CAVERN_VEHICLE_VTABLE_SIZE_1_1);
  EXPECT_TRUE(CAVERN_VTABLE_HAS(vt, cavern_vehicle_vtable, dynamics_interval_component));
  EXPECT_FALSE(CAVERN_VTABLE_HAS(vt, cavern_vehicle_vtable, scalar_component_step));
  VehicleRef v(cavern_vehicle_ref{inst.self(), vt});
  EXPECT_TRUE(v.has_dynamics_interval_component());
  EXPECT_FALSE(v.has_scalar_component_step());
  const cavern_interval* x = fixture_box;
  cavern_interval c{};
  v.dynamics_interval_component(2, x, fixture_u, fixture_force,
                                &c);  // = x[5], through the plugin's hook
  EXPECT_EQ(c.lo, -3);
  EXPECT_EQ(c.hi, 3);
  cavern_interval out{7, 7};
  EXPECT_FALSE(v.scalar_component_step(3, x[3], x[3], fixture_u, 0.01, &out));
  EXPECT_EQ(out.lo, 7);  // untouched
}

TEST(PluginLoader, HandleOutlivesTheRegistry) {
  PluginInstance inst;
  {
    PluginRegistry reg({CAVERN_FIXTURE_DIR});
    inst =
        reg.create(CAVERN_KIND_FILTER, "good_raw", Json::object(), nullptr, "s.json", "/filters/0");
  }
  // The library is still mapped: calling into it works after the registry is gone.
  cavern_filter_input in{};
  double v[4] = {1, 2, 3, 4};
  in.v_in = v;
  cavern_filter_output out{};
  ASSERT_EQ(inst.vtable<cavern_filter_vtable>()->filter(inst.self(), &in, &out), 0);
  EXPECT_EQ(out.v_safe[2], 3);
}

TEST(PluginLoader, RegistryListsRejectionsAndFindsByKindAndName) {
  PluginRegistry reg({CAVERN_FIXTURE_DIR});
  EXPECT_GE(reg.rejected().size(), 8u);
  EXPECT_NO_THROW(reg.find(CAVERN_KIND_FILTER, "good_raw", "x"));
  try {
    reg.find(CAVERN_KIND_VEHICLE, "good_raw", "s.json: /vehicle/plugin");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  "s.json: /vehicle/plugin: no vehicle plugin named 'good_raw' (available: ", 0),
              0u)
        << e.what();
  }
}

TEST(PluginLoader, CreateThatThrowsBecomesAnErrorWithThePointer) {
  PluginRegistry reg({CAVERN_FIXTURE_DIR});
  try {
    reg.create(CAVERN_KIND_FILTER, "create_throws", Json::object(), nullptr, "s.json",
               "/filters/1");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "s.json: /filters/1/params/gain: this fixture always refuses to be created");
  }
}

TEST(PluginLoader, ParamsAreValidatedByThePlugin) {
  PluginRegistry reg({CAVERN_FIXTURE_DIR});
  try {
    reg.create(CAVERN_KIND_FILTER, "filter_nan", Json{{"after_s", "soon"}}, nullptr, "s.json",
               "/filters/0");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "s.json: /filters/0/params/after_s: expected a number, got a string");
  }
  try {
    reg.create(CAVERN_KIND_FILTER, "filter_nan", Json{{"nope", 1}}, nullptr, "s.json",
               "/filters/0");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("s.json: /filters/0/params/nope: unknown key"),
              std::string::npos)
        << e.what();
  }
}

// The README's parameter reference is the output of `cavern plugins --markdown` for the
// built plugins, so a param added, renamed or re-documented in code shows up as a diff here.
TEST(PluginLoader, TheReadmeParameterReferenceIsWhatThePluginsSay) {
  const test::CliResult r = test::run_cavern("plugins --markdown", "CAVERN_PLUGIN_PATH=");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("#### `frontier_explorer` (planner"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find(CAVERN_SOURCE_DIR), std::string::npos) << "no file paths in the reference";
  const std::string readme = test::read_text(test::source_path("README.md"));
  const std::string begin = "<!-- cavern plugins --markdown: begin -->";
  const std::string end = "<!-- cavern plugins --markdown: end -->";
  const size_t b = readme.find(begin), e = readme.find(end);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  ASSERT_LT(b, e);
  const size_t from = b + begin.size();
  // the first line that differs, rather than two 20 kB strings
  std::istringstream have(readme.substr(from, e - from)), want("\n" + r.out + "\n");
  std::string a, b_line;
  for (int line = 1;; ++line) {
    const bool more_have = static_cast<bool>(std::getline(have, a));
    const bool more_want = static_cast<bool>(std::getline(want, b_line));
    if (!more_have && !more_want) break;
    ASSERT_EQ(more_have ? a : "(end)", more_want ? b_line : "(end)")
        << "README.md's parameter reference is stale at its line " << line
        << ": run bash ci/readme-params.sh";
  }
}

}  // namespace
}  // namespace cavern
