#include "core/scenario.hpp"

#include <cmath>
#include <filesystem>

#include "cavern/params.hpp"
#include "core/errors.hpp"

namespace cavern {
namespace fs = std::filesystem;

namespace {

const ParamTable<TimingConfig>& timing_table() {
  static const ParamTable<TimingConfig> t{
      number("physics_dt_s", &TimingConfig::physics_dt_s, "s", "plant integration step (RK4)",
             Range{0.0, 0.1, true, false}),
      number("control_dt_s", &TimingConfig::control_dt_s, "s",
             "control, filter and planner period; a multiple of physics_dt_s",
             Range{0.0, 1.0, true, false})};
  return t;
}

struct TransformJ {
  std::vector<double> translation{0, 0, 0};
  std::vector<double> rpy_deg{0, 0, 0};
  double scale = 1.0;
};
const ParamTable<TransformJ>& transform_table() {
  static const ParamTable<TransformJ> t{
      vector("translation", &TransformJ::translation, "m", "mesh placement", 3),
      vector("rpy_deg", &TransformJ::rpy_deg, "deg", "mesh rotation (roll, pitch, yaw)", 3),
      number("scale", &TransformJ::scale, "", "uniform mesh scale", positive())};
  return t;
}

struct StartJ {
  std::vector<double> position{0, 0, 1.5};
  double yaw_deg = 0.0;
};
const ParamTable<StartJ>& start_table() {
  static const ParamTable<StartJ> t{
      vector("position", &StartJ::position, "m", "start position (hover)", 3),
      number("yaw_deg", &StartJ::yaw_deg, "deg", "start heading", between(-360, 360))};
  return t;
}

struct CaveJ {
  std::string preset = "small";
  int seed = 1;
};
const ParamTable<CaveJ>& cave_table() {
  static const ParamTable<CaveJ> t{
      string("preset", &CaveJ::preset, "cave generator preset",
             {"paper", "small", "wall", "corridor", "box_room"}),
      integer("seed", &CaveJ::seed, "", "generator seed", between(0, 2e9))};
  return t;
}

const ParamTable<EstimateBound>& estimate_table() {
  static const ParamTable<EstimateBound> t{
      number("position_m", &EstimateBound::position_m, "m", "estimate error bound per axis",
             non_negative()),
      number("velocity_mps", &EstimateBound::velocity_mps, "m/s", "per axis", non_negative()),
      number("attitude_deg", &EstimateBound::attitude_deg, "deg", "per angle", non_negative()),
      number("rate_dps", &EstimateBound::rate_dps, "deg/s", "per body rate", non_negative()),
      number("correlation_s", &EstimateBound::correlation_s, "s",
             "time constant of the (bounded, correlated) estimate error", positive())};
  return t;
}

const ParamTable<DisturbanceConfig>& disturbance_table() {
  static const ParamTable<DisturbanceConfig> t{
      string("model", &DisturbanceConfig::model, "disturbance force model",
             {"none", "bounded_random", "constant", "steps"}),
      number("max_force_n", &DisturbanceConfig::max_force_n, "N", "per-axis force bound",
             non_negative()),
      number("correlation_s", &DisturbanceConfig::correlation_s, "s",
             "bounded_random: time constant", positive()),
      vector("direction", &DisturbanceConfig::direction, "", "constant/steps: force direction", 3),
      number("period_s", &DisturbanceConfig::period_s, "s", "steps: half period", positive())};
  return t;
}

const ParamTable<StopConfig>& stop_table() {
  static const ParamTable<StopConfig> t{
      boolean("on_collision", &StopConfig::on_collision, "end the run at the first contact"),
      number("on_explored", &StopConfig::on_explored, "",
             "end the run when coverage reaches this fraction (< 0: never)", between(-1, 1))};
  return t;
}

const ParamTable<OutputConfig>& output_table() {
  static const ParamTable<OutputConfig> t{
      number("log_rate_hz", &OutputConfig::log_rate_hz, "Hz", "timeseries.csv rate",
             Range{0, 10000, true, false}),
      integer("scan_every", &OutputConfig::scan_every, "", "save every N-th scan (0: none)",
              between(0, 1e9)),
      number("scans_from_s", &OutputConfig::scans_from_s, "s",
             "save scans only from this simulated time on (look at one event without saving "
             "the whole run)",
             Range{0, 1e9, false, false}),
      integer("traj_every", &OutputConfig::traj_every, "",
              "save the filter's predicted trajectory every N control ticks (0: none)",
              between(0, 1e9)),
      boolean("log_state", &OutputConfig::log_state,
              "append the plant's whole true state to timeseries.csv as state.<name> columns")};
  return t;
}

class Parser {
 public:
  // `file` locates relative paths; `label` names the input in messages.
  Parser(const Json& doc, const std::string& file, std::string label)
      : doc_(doc), file_(std::move(label)) {
    dir_ = fs::absolute(fs::path(file)).parent_path().string();
  }

  [[noreturn]] void fail(const std::string& ptr, const std::string& msg) const {
    throw InputError(located(file_, ptr, msg));
  }

  template <class T>
  T table(const ParamTable<T>& t, const Json& j, const std::string& ptr) const {
    try {
      return t.parse(j, ptr);
    } catch (const ParamError& e) {
      throw InputError(located(file_, "", e.what()));
    }
  }

  std::string resolve_path(const std::string& p) const {
    fs::path path(p);
    if (path.is_relative()) path = fs::path(dir_) / path;
    return path.lexically_normal().string();
  }

  const Json* child(const Json& obj, const char* key) const {
    auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }

  void only_keys(const Json& obj, const std::string& ptr,
                 std::initializer_list<const char*> keys) const {
    if (!obj.is_object()) fail(ptr.empty() ? "/" : ptr, "expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      bool ok = false;
      for (const char* k : keys) ok = ok || it.key() == k;
      if (!ok) {
        std::string known;
        for (const char* k : keys) known += (known.empty() ? "" : ", ") + std::string(k);
        fail(ptr + "/" + it.key(), "unknown key (known: " + known + ")");
      }
    }
  }

  PluginSpec plugin(const Json& j, const std::string& ptr) const {
    only_keys(j, ptr, {"plugin", "params"});
    PluginSpec s;
    s.ptr = ptr;
    const Json* p = child(j, "plugin");
    if (!p) fail(ptr + "/plugin", "required key is missing");
    if (!p->is_string() || p->get<std::string>().empty())
      fail(ptr + "/plugin", "expected a plugin name (string)");
    s.plugin = p->get<std::string>();
    if (const Json* pr = child(j, "params")) {
      if (!pr->is_object()) fail(ptr + "/params", "expected an object");
      s.params = *pr;
    }
    return s;
  }

  Scenario parse() const {
    Scenario sc;
    sc.file = file_;
    sc.dir = dir_;
    const Json& d = doc_;
    only_keys(d, "",
              {"name", "description", "seed", "duration_s", "timing", "world", "vehicle", "sensors",
               "uncertainty", "planner", "filters", "backup", "stop", "output", "plugin_path",
               "variant"});
    auto str = [&](const char* k, bool required) -> std::string {
      const Json* j = child(d, k);
      if (!j) {
        if (required) fail(std::string("/") + k, "required key is missing");
        return "";
      }
      if (!j->is_string()) fail(std::string("/") + k, "expected a string");
      return j->get<std::string>();
    };
    sc.name = str("name", true);
    if (sc.name.empty() || sc.name.find('/') != std::string::npos)
      fail("/name", "expected a non-empty name without '/'");
    sc.description = str("description", false);
    sc.variant = str("variant", false);
    if (const Json* j = child(d, "seed")) {
      if (!j->is_number_integer() || j->get<long long>() < 0 || j->get<long long>() > 2000000000)
        fail("/seed", "expected an integer in [0, 2000000000]");
      sc.seed = static_cast<int>(j->get<long long>());
    }
    if (const Json* j = child(d, "duration_s")) {
      if (!j->is_number() || !(j->get<double>() > 0) || j->get<double>() > 1e6)
        fail("/duration_s", "expected a positive number of seconds (at most 1e6)");
      sc.duration_s = j->get<double>();
    } else {
      fail("/duration_s", "required key is missing");
    }
    if (const Json* j = child(d, "timing")) sc.timing = table(timing_table(), *j, "/timing");
    double ratio = sc.timing.control_dt_s / sc.timing.physics_dt_s;
    if (std::fabs(ratio - std::round(ratio)) > 1e-9 * ratio || std::round(ratio) < 1)
      fail("/timing/control_dt_s", "expected a whole multiple of physics_dt_s (" +
                                       format_double(sc.timing.physics_dt_s) + ")");

    if (const Json* w = child(d, "world")) parse_world(*w, sc.world);

    const Json* v = child(d, "vehicle");
    if (!v) fail("/vehicle", "required key is missing");
    sc.vehicle = plugin(*v, "/vehicle");
    if (const Json* b = child(d, "backup"))
      sc.backup = plugin(*b, "/backup");
    else
      sc.backup = PluginSpec{"stop_hover", Json::object(), "/backup"};
    if (const Json* p = child(d, "planner"))
      sc.planner = plugin(*p, "/planner");
    else
      sc.planner = PluginSpec{"constant_velocity", Json::object(), "/planner"};
    if (const Json* f = child(d, "filters")) {
      if (!f->is_array()) fail("/filters", "expected an array of {plugin, params}");
      for (size_t i = 0; i < f->size(); ++i)
        sc.filters.push_back(plugin((*f)[i], "/filters/" + std::to_string(i)));
    }
    if (const Json* s = child(d, "sensors")) {
      only_keys(*s, "/sensors", {"lidar", "obstacles"});
      if (const Json* o = child(*s, "obstacles")) {
        only_keys(*o, "/sensors/obstacles",
                  {"keep_scans", "index", "keep_near_m", "keep_near_voxel_m", "unknown"});
        if (const Json* k = child(*o, "keep_scans")) {
          if (!k->is_number_integer() || k->get<long long>() < 1 || k->get<long long>() > 100)
            fail("/sensors/obstacles/keep_scans", "expected an integer in [1, 100]");
          sc.keep_scans = k->get<int>();
        }
        if (const Json* r = child(*o, "keep_near_m")) {
          if (!r->is_number() || !(r->get<double>() >= 0 && r->get<double>() <= 20))
            fail("/sensors/obstacles/keep_near_m", "expected a number of metres in [0, 20]");
          sc.keep_near_m = r->get<double>();
        }
        if (const Json* vox = child(*o, "keep_near_voxel_m")) {
          if (!vox->is_number() || !(vox->get<double>() >= 0.005 && vox->get<double>() <= 1))
            fail("/sensors/obstacles/keep_near_voxel_m",
                 "expected a number of metres in [0.005, 1]");
          sc.keep_near_voxel_m = vox->get<double>();
        }
        if (const Json* u = child(*o, "unknown")) {
          const std::string at = "/sensors/obstacles/unknown";
          if (!u->is_object())
            fail(at, "expected an object {within_m, cell_m, start_free_m, filters, occupied}");
          only_keys(*u, at, {"within_m", "cell_m", "start_free_m", "filters", "occupied"});
          auto metres = [&](const char* key, double lo, double hi, const char* range, double& out) {
            if (const Json* m = child(*u, key)) {
              if (!m->is_number() || !(m->get<double>() >= lo && m->get<double>() <= hi))
                fail(at + "/" + key, std::string("expected a number of metres in ") + range);
              out = m->get<double>();
            }
          };
          sc.unknown.within_m = 4.0;  // on when the object is given
          metres("within_m", 0, 20, "[0, 20]", sc.unknown.within_m);
          metres("cell_m", 0.05, 1, "[0.05, 1]", sc.unknown.cell_m);
          metres("start_free_m", 0, 20, "[0, 20]", sc.unknown.start_free_m);
          if (const Json* occ = child(*u, "occupied")) {
            if (!occ->is_boolean()) fail(at + "/occupied", "expected true or false");
            sc.unknown.occupied = occ->get<bool>();
          }
          if (const Json* names = child(*u, "filters")) {
            if (!names->is_array())
              fail(at + "/filters", "expected an array of filter plugin names");
            for (size_t i = 0; i < names->size(); ++i) {
              const Json& nm = (*names)[i];
              bool found = false;
              for (const auto& f : sc.filters) found = found || (nm.is_string() && nm == f.plugin);
              if (!found)
                fail(at + "/filters/" + std::to_string(i),
                     "expected the plugin name of one of the scenario's filters");
              sc.unknown.filters.push_back(nm.get<std::string>());
            }
          }
        }
        if (const Json* x = child(*o, "index")) {
          if (!x->is_string() || (*x != "windowed" && *x != "single"))
            fail("/sensors/obstacles/index", "expected \"windowed\" or \"single\"");
          sc.obstacle_index = x->get<std::string>();
        }
      }
      if (const Json* l = child(*s, "lidar")) {
        if (!l->is_object()) fail("/sensors/lidar", "expected an object");
        sc.lidar = *l;
      }
    }
    if (const Json* u = child(d, "uncertainty")) {
      only_keys(*u, "/uncertainty", {"estimate_bound", "disturbance"});
      if (const Json* e = child(*u, "estimate_bound"))
        sc.estimate = table(estimate_table(), *e, "/uncertainty/estimate_bound");
      if (const Json* e = child(*u, "disturbance"))
        sc.disturbance = table(disturbance_table(), *e, "/uncertainty/disturbance");
      const auto& dir = sc.disturbance.direction;
      if (std::hypot(dir[0], dir[1], dir[2]) == 0)
        fail("/uncertainty/disturbance/direction", "expected a non-zero vector");
    }
    if (const Json* s = child(d, "stop")) sc.stop = table(stop_table(), *s, "/stop");
    if (const Json* o = child(d, "output")) sc.output = table(output_table(), *o, "/output");
    if (1.0 / sc.output.log_rate_hz < sc.timing.physics_dt_s)
      fail("/output/log_rate_hz", "expected a rate no faster than the physics rate");
    if (const Json* pp = child(d, "plugin_path")) {
      if (!pp->is_array()) fail("/plugin_path", "expected an array of folders");
      for (size_t i = 0; i < pp->size(); ++i) {
        if (!(*pp)[i].is_string()) fail("/plugin_path/" + std::to_string(i), "expected a string");
        sc.plugin_path.push_back(resolve_path((*pp)[i].get<std::string>()));
      }
    }
    return sc;
  }

  void parse_world(const Json& w, WorldConfig& out) const {
    only_keys(w, "/world", {"mesh", "cave", "transform", "start", "free_grid"});
    out.present = true;
    const Json* mesh = child(w, "mesh");
    const Json* cave = child(w, "cave");
    if (mesh && cave) fail("/world", "expected either mesh or cave, not both");
    if (mesh) {
      if (!mesh->is_string() || mesh->get<std::string>().empty())
        fail("/world/mesh", "expected a file path (string)");
      out.mesh = resolve_path(mesh->get<std::string>());
      std::error_code ec;
      if (!fs::is_regular_file(out.mesh, ec))
        fail("/world/mesh", "mesh file not found: " + out.mesh);
    } else if (cave) {
      CaveJ c = table(cave_table(), *cave, "/world/cave");
      out.cave_preset = c.preset;
      out.cave_seed = c.seed;
    } else {
      out.present = false;
    }
    if (const Json* t = child(w, "transform")) {
      TransformJ tf = table(transform_table(), *t, "/world/transform");
      out.translation = tf.translation;
      out.rpy_deg = tf.rpy_deg;
      out.scale = tf.scale;
    }
    if (const Json* s = child(w, "start")) {
      StartJ st = table(start_table(), *s, "/world/start");
      out.start_position = st.position;
      out.start_yaw_deg = st.yaw_deg;
      out.start_given = true;
    }
    if (const Json* g = child(w, "free_grid")) {
      if (!g->is_string()) fail("/world/free_grid", "expected a file path (string)");
      out.free_grid = resolve_path(g->get<std::string>());
      std::error_code ec;
      if (!fs::is_regular_file(out.free_grid, ec))
        fail("/world/free_grid", "file not found: " + out.free_grid);
    }
  }

 private:
  const Json& doc_;
  std::string file_;
  std::string dir_;
};

Json plugin_json(const PluginSpec& s) { return {{"plugin", s.plugin}, {"params", s.params}}; }

}  // namespace

int Scenario::control_ratio() const {
  return static_cast<int>(std::lround(timing.control_dt_s / timing.physics_dt_s));
}

Json Scenario::resolved() const {
  Json j;
  j["name"] = name;
  j["description"] = description;
  if (!variant.empty()) j["variant"] = variant;
  j["seed"] = seed;
  j["duration_s"] = duration_s;
  j["timing"] = timing_table().to_json(timing);
  if (world.present) {
    Json w;
    if (!world.mesh.empty()) w["mesh"] = world.mesh;
    if (!world.cave_preset.empty())
      w["cave"] = {{"preset", world.cave_preset}, {"seed", world.cave_seed}};
    w["transform"] = {
        {"translation", world.translation}, {"rpy_deg", world.rpy_deg}, {"scale", world.scale}};
    if (world.start_given || world.cave_preset.empty())
      w["start"] = {{"position", world.start_position}, {"yaw_deg", world.start_yaw_deg}};
    if (!world.free_grid.empty()) w["free_grid"] = world.free_grid;
    j["world"] = w;
  } else {
    j["world"] = {
        {"start", {{"position", world.start_position}, {"yaw_deg", world.start_yaw_deg}}}};
  }
  j["vehicle"] = plugin_json(vehicle);
  if (lidar) {
    j["sensors"] = {{"lidar", *lidar},
                    {"obstacles", {{"keep_scans", keep_scans}, {"index", obstacle_index}}}};
    if (keep_near_m > 0) {  // only when on, so that earlier runs' outputs stay as they were
      j["sensors"]["obstacles"]["keep_near_m"] = keep_near_m;
      j["sensors"]["obstacles"]["keep_near_voxel_m"] = keep_near_voxel_m;
    }
    if (unknown.within_m > 0) {  // likewise
      Json& u = j["sensors"]["obstacles"]["unknown"];
      u = {{"within_m", unknown.within_m},
           {"cell_m", unknown.cell_m},
           {"start_free_m", unknown.start_free_m},
           {"filters", unknown.filters}};
      if (unknown.occupied) u["occupied"] = true;  // likewise
    }
  }
  j["uncertainty"] = {{"estimate_bound", estimate_table().to_json(estimate)},
                      {"disturbance", disturbance_table().to_json(disturbance)}};
  j["planner"] = plugin_json(planner);
  j["filters"] = Json::array();
  for (const auto& f : filters) j["filters"].push_back(plugin_json(f));
  j["backup"] = plugin_json(backup);
  j["stop"] = stop_table().to_json(stop);
  j["output"] = output_table().to_json(output);
  if (!plugin_path.empty()) j["plugin_path"] = plugin_path;
  return j;
}

Scenario parse_scenario(const Json& doc, const std::string& file, const std::string& label) {
  return Parser(doc, file, label.empty() ? file : label).parse();
}

Scenario load_scenario(const std::string& path, const ScenarioOverrides& o) {
  Json doc = read_json_file(path);
  if (!doc.is_object()) throw InputError(located(path, "/", "expected a scenario object"));
  // A pointer in a message is into the patched document, so name what patched it as well.
  std::string label = path;
  if (!o.patch_file.empty()) {
    merge_patch(doc, read_json_file(o.patch_file));
    label += " with --patch " + o.patch_file;
  }
  if (!o.sets.empty()) label += std::string(o.patch_file.empty() ? " with" : " and") + " --set";
  for (const auto& s : o.sets) set_pointer(doc, s, label);
  if (o.seed) doc["seed"] = *o.seed;
  if (!o.variant.empty()) doc["variant"] = o.variant;
  return parse_scenario(doc, path, label);
}

}  // namespace cavern
