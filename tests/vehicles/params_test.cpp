// Parameter validation of the vehicle and backup plugins: rejections name the JSON pointer,
// defaults are documented and round-trip.
#include <gtest/gtest.h>

#include <functional>
#include <ostream>
#include <string>

#include "backups/stop_hover/stop_hover.hpp"
#include "vehicles/point_mass/point_mass_model.hpp"
#include "vehicles/quadrotor16/quadrotor16_model.hpp"

namespace cavern::plugins {
namespace {

// Type-erased view of one plugin's ParamTable.
struct TableView {
  std::string name;
  std::function<void(const std::string&)> parse;          // throws ParamError
  std::function<Json(const std::string&)> parse_to_json;  // parse, then back to JSON
  std::function<Json()> default_json;                     // to_json(Params{})
  std::function<std::string()> doc;
};

template <class Model>
TableView view(const std::string& name) {
  const auto& t = Model::param_table();
  return {name, [&t](const std::string& s) { (void)t.parse_text(s); },
          [&t](const std::string& s) { return t.to_json(t.parse_text(s)); },
          [&t] { return t.to_json(typename Model::Params{}); }, [&t] { return t.doc_json(); }};
}

TableView table(const std::string& name) {
  if (name == "quadrotor16") return view<Quadrotor16Model>(name);
  if (name == "point_mass") return view<PointMassModel>(name);
  return view<StopHover>(name);
}

struct RejectCase {
  const char* plugin;
  const char* json;
  const char* expected;  // the message starts with this (pointer first)
};
void PrintTo(const RejectCase& c, std::ostream* os) { *os << c.plugin << " " << c.json; }

class ParamRejectionTest : public ::testing::TestWithParam<RejectCase> {};

TEST_P(ParamRejectionTest, NamesThePointer) {
  const auto& c = GetParam();
  try {
    table(c.plugin).parse(c.json);
    FAIL() << c.plugin << " accepted " << c.json;
  } catch (const ParamError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(c.expected, 0), 0u)
        << "message: " << e.what() << "\nexpected prefix: " << c.expected;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Vehicles, ParamRejectionTest,
    ::testing::Values(
        RejectCase{"quadrotor16", R"({"mass_kgg": 1.2})", "/mass_kgg: unknown key (known: mass_kg"},
        RejectCase{"quadrotor16", R"({"mass_kg": "1.2"})",
                   "/mass_kg: expected a number, got a string"},
        RejectCase{"quadrotor16", R"({"mass_kg": 0})", "/mass_kg: expected a number in (0, inf]"},
        RejectCase{"quadrotor16", R"({"kf": -1e-5})", "/kf: expected a number in (0, inf]"},
        RejectCase{"quadrotor16", R"({"gain_v": null})", "/gain_v: expected a number, got null"},
        RejectCase{"quadrotor16", R"({"max_tilt_deg": 85})",
                   "/max_tilt_deg: expected a number in (0, 80]"},
        RejectCase{"quadrotor16", R"({"v_min_v": 6, "v_max_v": 5})",
                   "/v_max_v: expected a number greater than v_min_v"},
        RejectCase{"quadrotor16", R"({"v_max_v": 4})", "/v_max_v: the vehicle cannot hover"},
        RejectCase{"quadrotor16", R"([1, 2])", "/: expected an object of params"},
        RejectCase{"quadrotor16", R"({"mass_kg": )", "/: params are not valid JSON"},
        RejectCase{"point_mass", R"({"tau": 0.3})", "/tau: unknown key"},
        RejectCase{"point_mass", R"({"time_constant_s": 0})",
                   "/time_constant_s: expected a number in (0, inf]"},
        RejectCase{"point_mass", R"({"max_accel_mps2": [10]})",
                   "/max_accel_mps2: expected a number, got an array"},
        RejectCase{"stop_hover", R"({"speed": 1})", "/speed: unknown key"},
        RejectCase{"stop_hover", R"({"max_speed_mps": true})",
                   "/max_speed_mps: expected a number, got a boolean"},
        RejectCase{"stop_hover", R"({"max_tilt_deg": 91})",
                   "/max_tilt_deg: expected a number in (0, 90]"},
        RejectCase{"stop_hover", R"({"max_rate_dps": -5})",
                   "/max_rate_dps: expected a number in (0, inf]"}));

class ParamDefaultsTest : public ::testing::TestWithParam<const char*> {};

// Empty params give the code defaults, the documentation lists every key with its default,
// and JSON -> struct -> JSON is unchanged.
TEST_P(ParamDefaultsTest, DocumentedAndRoundTrip) {
  const TableView t = table(GetParam());
  const Json defaults = t.default_json();
  EXPECT_EQ(t.parse_to_json("{}"), defaults);
  EXPECT_EQ(t.parse_to_json(""), defaults);
  const Json doc = Json::parse(t.doc());
  ASSERT_TRUE(doc.is_array());
  EXPECT_EQ(doc.size(), defaults.size());
  for (const auto& e : doc) {
    const std::string key = e.at("key");
    ASSERT_TRUE(defaults.contains(key)) << key;
    EXPECT_EQ(e.at("default"), defaults.at(key)) << key;
    // every quantity has a unit; a switch (boolean) has none
    if (e.at("type") != "boolean")
      EXPECT_FALSE(e.at("unit").get<std::string>().empty()) << key << " has no unit";
    else
      EXPECT_TRUE(e.at("unit").get<std::string>().empty()) << key;
    EXPECT_FALSE(e.at("doc").get<std::string>().empty()) << key;
  }
  EXPECT_EQ(t.parse_to_json(defaults.dump()), defaults);
}

INSTANTIATE_TEST_SUITE_P(Vehicles, ParamDefaultsTest,
                         ::testing::Values("quadrotor16", "point_mass", "stop_hover"));

TEST(Quadrotor16Params, OverridesAreApplied) {
  const auto p = Quadrotor16Model::param_table().parse_text(
      R"({"mass_kg": 1.5, "gain_v": 0.1, "collision_radius_m": 0.3})");
  EXPECT_EQ(p.mass_kg, 1.5);
  EXPECT_EQ(p.gain_v, 0.1);
  const Quadrotor16Model m(p);
  EXPECT_EQ(m.info().collision_radius_m, 0.3);
  EXPECT_EQ(m.info().mass_kg, 1.5);
}

}  // namespace
}  // namespace cavern::plugins
