// The built quadrotor16, point_mass and stop_hover libraries through the real dlopen path:
// descriptor, create/destroy, param errors, and that the vtables agree with the model classes.
// Compiled with -frounding-math (it calls dynamics_interval under a RoundingGuard).
#include <cavern/plugin_abi.h>
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <array>
#include <cavern/interval.hpp>
#include <cavern/params.hpp>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include "backups/stop_hover/stop_hover.hpp"
#include "vehicles/point_mass/point_mass_model.hpp"
#include "vehicles/quadrotor16/quadrotor16_model.hpp"

namespace cavern::plugins {
namespace {

class Library {
 public:
  explicit Library(const std::string& name) {
    const std::string path = std::string(CAVERN_TEST_PLUGIN_DIR) + "/" + name + ".so";
    dlerror();
    handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle_) {
      error_ = dlerror();
      return;
    }
    auto entry = reinterpret_cast<cavern_entry_fn>(dlsym(handle_, CAVERN_ENTRY_SYMBOL));
    if (entry) desc_ = entry();
  }
  ~Library() {
    if (handle_) dlclose(handle_);
  }
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;
  const cavern_descriptor* desc() const { return desc_; }
  const std::string& error() const { return error_; }

 private:
  void* handle_ = nullptr;
  const cavern_descriptor* desc_ = nullptr;
  std::string error_;
};

struct PluginCase {
  const char* name;
  uint32_t kind;
  const char* bad_params;
  const char* expected_error;
};
void PrintTo(const PluginCase& c, std::ostream* os) { *os << c.name; }

class PluginAdapterTest : public ::testing::TestWithParam<PluginCase> {};

TEST_P(PluginAdapterTest, DescriptorCreateAndErrors) {
  const auto& c = GetParam();
  Library lib(c.name);
  ASSERT_TRUE(lib.desc()) << lib.error();
  const cavern_descriptor* d = lib.desc();
  EXPECT_EQ(d->abi_version, CAVERN_ABI_VERSION);
  EXPECT_EQ(d->descriptor_size, sizeof(cavern_descriptor));
  EXPECT_EQ(d->kind, c.kind);
  EXPECT_STREQ(d->name, c.name);
  EXPECT_STRNE(d->version, "");
  ASSERT_TRUE(d->vtable);
  const Json doc = Json::parse(d->params_doc);
  EXPECT_TRUE(doc.is_array() && !doc.empty());

  char err[512] = "";
  void* ok = d->create("{}", nullptr, err, sizeof err);
  ASSERT_TRUE(ok) << err;
  d->destroy(ok);
  void* bad = d->create(c.bad_params, nullptr, err, sizeof err);
  EXPECT_EQ(bad, nullptr);
  EXPECT_EQ(std::string(err).rfind(c.expected_error, 0), 0u) << err;
}

INSTANTIATE_TEST_SUITE_P(
    Plugins, PluginAdapterTest,
    ::testing::Values(PluginCase{"quadrotor16", CAVERN_KIND_VEHICLE, R"({"mass_kg": -1})",
                                 "/mass_kg: expected a number in (0, inf]"},
                      PluginCase{"point_mass", CAVERN_KIND_VEHICLE, R"({"mass": 1})",
                                 "/mass: unknown key"},
                      PluginCase{"stop_hover", CAVERN_KIND_BACKUP, R"({"max_tilt_deg": "15"})",
                                 "/max_tilt_deg: expected a number, got a string"}),
    [](const auto& pinfo) { return std::string(pinfo.param.name); });

// Runs the vehicle vtable and the model class side by side on the same inputs.
template <class Model>
void check_vehicle_twin(const char* name, const char* params) {
  Library lib(name);
  ASSERT_TRUE(lib.desc()) << lib.error();
  const auto* vt = static_cast<const cavern_vehicle_vtable*>(lib.desc()->vtable);
  ASSERT_EQ(vt->vtable_size, sizeof(cavern_vehicle_vtable));
  char err[512] = "";
  void* self = lib.desc()->create(params, nullptr, err, sizeof err);
  ASSERT_TRUE(self) << err;
  const Model model(Model::param_table().parse_text(params));

  cavern_vehicle_info info{};
  ASSERT_EQ(vt->info(self, &info), 0);
  EXPECT_EQ(info.state_dim, static_cast<uint32_t>(Model::kStateDim));
  EXPECT_EQ(info.input_dim, static_cast<uint32_t>(Model::kInputDim));
  EXPECT_EQ(info.mass_kg, model.params().mass_kg);
  EXPECT_STREQ(info.state_names[0], "x");

  const size_t n = info.state_dim;
  std::vector<double> x(n), x_model(n), xd(n), xd_model(n);
  const double pos[3] = {1, 2, 3};
  ASSERT_EQ(vt->hover_state(self, pos, 0.5, x.data()), 0);
  model.hover_state(pos, 0.5, x_model.data());
  EXPECT_EQ(x, x_model);
  x[3] += 0.5;  // moving, so that the controller and f have work to do
  const double v_des[4] = {1.0, -0.5, 0.2, 0.1};
  double u[CAVERN_MAX_INPUT], u_model[CAVERN_MAX_INPUT];
  ASSERT_EQ(vt->controller(self, x.data(), v_des, u), 0);
  model.controller(x.data(), v_des, u_model);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(u[i], u_model[i]);
  const double dist[3] = {0.5, -0.5, 0.25};
  ASSERT_EQ(vt->dynamics(self, x.data(), u, dist, xd.data()), 0);
  model.dynamics(x.data(), u, dist, xd_model.data());
  EXPECT_EQ(xd, xd_model);

  std::vector<cavern_interval> xi(n), xdi(n);
  for (size_t i = 0; i < n; ++i) xi[i] = {x[i] - 1e-6, x[i] + 1e-6};
  const cavern_interval di[3] = {{0.4, 0.6}, {-0.6, -0.4}, {0.25, 0.25}};
  int rc;
  {
    RoundingGuard guard;
    rc = vt->dynamics_interval(self, xi.data(), u, di, xdi.data());
  }
  ASSERT_EQ(rc, 0);
  for (size_t i = 0; i < n; ++i) {
    EXPECT_LE(xdi[i].lo, xd[i]) << i;
    EXPECT_GE(xdi[i].hi, xd[i]) << i;
  }

  cavern_kinematics k{};
  ASSERT_EQ(vt->kinematics(self, x.data(), &k), 0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(k.position[i], x[i]);
    EXPECT_EQ(k.velocity[i], x[3 + i]);
  }
  cavern_kinematics_interval ki{};
  ASSERT_EQ(vt->kinematics_interval(self, xi.data(), &ki), 0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ki.velocity[i].lo, xi[3 + i].lo);
  if (vt->normalize) {
    EXPECT_EQ(vt->normalize(self, x.data()), 0);
  }
  lib.desc()->destroy(self);
}

TEST(PluginTwins, Quadrotor16VtableMatchesModel) {
  check_vehicle_twin<Quadrotor16Model>("quadrotor16", R"({"mass_kg": 1.3})");
}

TEST(PluginTwins, PointMassVtableMatchesModel) {
  check_vehicle_twin<PointMassModel>("point_mass", R"({"time_constant_s": 0.5})");
}

TEST(PluginTwins, StopHoverVtableMatchesClass) {
  Library lib("stop_hover");
  ASSERT_TRUE(lib.desc()) << lib.error();
  const auto* vt = static_cast<const cavern_backup_vtable*>(lib.desc()->vtable);
  ASSERT_EQ(vt->vtable_size, sizeof(cavern_backup_vtable));
  const char* params = R"({"max_speed_mps": 1.0})";
  char err[512] = "";
  void* self = lib.desc()->create(params, nullptr, err, sizeof err);
  ASSERT_TRUE(self) << err;
  const StopHover b(StopHover::param_table().parse_text(params));
  cavern_kinematics k{};
  k.velocity[0] = 0.3;
  k.rpy[0] = 0.05;
  double v[4], h, h_model = b.backup_set(k);
  ASSERT_EQ(vt->velocity(self, &k, v), 0);
  for (double c : v) EXPECT_EQ(c, 0.0);
  ASSERT_TRUE(CAVERN_VTABLE_HAS(vt, cavern_backup_vtable, velocity_near));
  ASSERT_EQ(vt->velocity_near(self, &k, nullptr, v), 0);  // no cloud: zero
  for (double c : v) EXPECT_EQ(c, 0.0);
  ASSERT_EQ(vt->backup_set(self, &k, &h), 0);
  EXPECT_EQ(h, h_model);
  cavern_kinematics_interval ki{};
  ki.velocity[0] = {0.25, 0.35};
  ki.rpy[0] = {0.0, 0.1};
  double lower;
  ASSERT_TRUE(vt->backup_set_interval);
  {
    RoundingGuard guard;
    ASSERT_EQ(vt->backup_set_interval(self, &ki, &lower), 0);
  }
  EXPECT_LE(lower, h_model);
  lib.desc()->destroy(self);
}

}  // namespace
}  // namespace cavern::plugins
