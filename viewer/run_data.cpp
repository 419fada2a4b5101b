#include "viewer/run_data.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/errors.hpp"

namespace cavern::viewer {
namespace fs = std::filesystem;

namespace {

std::string slurp(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": missing (" + what + ")");
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a folder, expected " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading (" + what + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string trim(std::string s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == sep) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

bool parse_number(const std::string& s, double& v) {
  if (s.empty() || s == "nan" || s == "NaN" || s == "null" || s == "-nan") {
    v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && end != s.c_str();
}

P3 vec3(const Json& j, const std::string& file, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(file + ": " + where + ": expected [x, y, z] numbers");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

std::vector<P3> vec3_list(const Json& j, const std::string& file, const std::string& where) {
  std::vector<P3> out;
  if (j.is_null()) return out;
  if (!j.is_array()) throw InputError(file + ": " + where + ": expected an array of [x, y, z]");
  for (size_t i = 0; i < j.size(); ++i)
    out.push_back(vec3(j[i], file, where + "/" + std::to_string(i)));
  return out;
}

double lerp(double a, double b, double f) { return a + (b - a) * f; }

}  // namespace

bool Table::has(const std::string& name) const { return find(name) != nullptr; }

const std::vector<double>* Table::find(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return &cols[i];
  return nullptr;
}

const std::vector<double>& Table::col(const std::string& name) const {
  const auto* c = find(name);
  if (!c) throw InputError(file + ": expected a column named '" + name + "' in the header row");
  return *c;
}

Table read_csv(const std::string& path) {
  const std::string text = slurp(path, "a CSV file with a header row");
  Table t;
  t.file = path;
  std::istringstream in(text);
  std::string line;
  size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    auto cells = split(line, ',');
    if (t.names.empty()) {
      t.names = cells;
      for (const auto& n : t.names)
        if (n.empty())
          throw InputError(path +
                           ": line 1: expected a header row of column names, got an empty "
                           "name");
      t.cols.resize(t.names.size());
      continue;
    }
    if (cells.size() != t.names.size())
      throw InputError(path + ": line " + std::to_string(lineno) + ": expected " +
                       std::to_string(t.names.size()) + " fields as in the header, got " +
                       std::to_string(cells.size()));
    for (size_t c = 0; c < cells.size(); ++c) {
      double v;
      if (!parse_number(cells[c], v))
        throw InputError(path + ": line " + std::to_string(lineno) + ", column '" + t.names[c] +
                         "': expected a number, got '" + cells[c] + "'");
      t.cols[c].push_back(v);
    }
  }
  if (t.names.empty()) throw InputError(path + ": empty, expected a header row");
  return t;
}

// ------------------------------------------------------------------ PLY points

std::vector<float> read_ply_points(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open PLY point cloud");
  std::string line;
  std::getline(in, line);
  if (trim(line) != "ply") throw InputError(path + ": expected a PLY file (first line 'ply')");
  enum Fmt { Ascii, Le, Be } fmt = Ascii;
  struct Prop {
    std::string name, type;
    bool list = false;
  };
  struct Elem {
    std::string name;
    size_t count = 0;
    std::vector<Prop> props;
  };
  std::vector<Elem> elems;
  bool ended = false;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii")
        fmt = Ascii;
      else if (f == "binary_little_endian")
        fmt = Le;
      else if (f == "binary_big_endian")
        fmt = Be;
      else
        throw InputError(path + ": unknown PLY format '" + f + "'");
    } else if (kw == "element") {
      Elem e;
      ls >> e.name >> e.count;
      elems.push_back(e);
    } else if (kw == "property") {
      if (elems.empty()) throw InputError(path + ": PLY property before any element");
      Prop p;
      ls >> p.type;
      if (p.type == "list") {
        std::string ct, it;
        ls >> ct >> it;
        p.list = true;
        p.type = ct + ":" + it;
      }
      ls >> p.name;
      elems.back().props.push_back(p);
    } else if (kw == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw InputError(path + ": PLY header has no end_header");
  if (elems.empty() || elems[0].name != "vertex")
    throw InputError(path + ": expected 'element vertex' first in the PLY header");
  const Elem& v = elems[0];
  auto tsize = [&](const std::string& ty) -> size_t {
    if (ty == "char" || ty == "uchar" || ty == "int8" || ty == "uint8") return 1;
    if (ty == "short" || ty == "ushort" || ty == "int16" || ty == "uint16") return 2;
    if (ty == "int" || ty == "uint" || ty == "int32" || ty == "uint32" || ty == "float" ||
        ty == "float32")
      return 4;
    if (ty == "double" || ty == "float64") return 8;
    throw InputError(path + ": unsupported PLY property type '" + ty + "'");
  };
  int ix[3] = {-1, -1, -1};
  size_t off[3] = {0, 0, 0}, stride = 0;
  for (size_t i = 0; i < v.props.size(); ++i) {
    const Prop& p = v.props[i];
    if (p.list) throw InputError(path + ": list property in PLY vertex element is not supported");
    const int a = p.name == "x" ? 0 : p.name == "y" ? 1 : p.name == "z" ? 2 : -1;
    if (a >= 0) {
      const bool fl =
          p.type == "float" || p.type == "float32" || p.type == "double" || p.type == "float64";
      if (!fl)
        throw InputError(path + ": vertex property " + p.name + " must be float or double, is " +
                         p.type);
      ix[a] = static_cast<int>(i);
      off[a] = stride;
    }
    stride += tsize(p.type);
  }
  if (ix[0] < 0 || ix[1] < 0 || ix[2] < 0)
    throw InputError(path + ": expected vertex properties x, y, z");
  if (v.count > (size_t(1) << 31)) throw InputError(path + ": vertex count too large");
  std::vector<float> out;
  out.reserve(3 * v.count);
  if (fmt == Ascii) {
    for (size_t k = 0; k < v.count; ++k) {
      std::vector<double> vals(v.props.size());
      for (auto& x : vals)
        if (!(in >> x))
          throw InputError(path + ": truncated ASCII PLY at vertex " + std::to_string(k));
      for (int a = 0; a < 3; ++a) out.push_back(static_cast<float>(vals[size_t(ix[a])]));
    }
    return out;
  }
  std::vector<char> buf(stride * v.count);
  in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
  if (static_cast<size_t>(in.gcount()) != buf.size())
    throw InputError(path + ": truncated binary PLY: expected " + std::to_string(v.count) +
                     " vertices of " + std::to_string(stride) + " bytes");
  const bool swap = fmt == Be;
  for (size_t k = 0; k < v.count; ++k) {
    const char* rec = buf.data() + k * stride;
    for (int a = 0; a < 3; ++a) {
      const Prop& p = v.props[size_t(ix[a])];
      const size_t n = tsize(p.type);
      char b[8];
      std::memcpy(b, rec + off[a], n);
      if (swap) std::reverse(b, b + n);
      double val;
      if (n == 4) {
        float f;
        std::memcpy(&f, b, 4);
        val = f;
      } else {
        std::memcpy(&val, b, 8);
      }
      out.push_back(static_cast<float>(val));
    }
  }
  return out;
}

// ------------------------------------------------------------------ planner diagnostics

std::vector<PlannerSnapshot> read_planner_jsonl(const std::string& path) {
  const std::string text = slurp(path, "planner diagnostics, one JSON object a line");
  std::vector<PlannerSnapshot> out;
  std::istringstream in(text);
  std::string line;
  size_t lineno = 0;
  PlannerSnapshot prev;
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    const std::string where = "line " + std::to_string(lineno);
    Json j = Json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object())
      throw InputError(path + ": " + where + ": expected one JSON object");
    if (!j.contains("t") || !j["t"].is_number())
      throw InputError(path + ": " + where + ": expected key \"t\" (number, s)");
    // Keys left out keep their previous value; null or [] clears them.
    PlannerSnapshot s = prev;
    s.t = j["t"].get<double>();
    if (j.contains("path")) s.path = vec3_list(j["path"], path, where + ": /path");
    if (j.contains("spline")) s.spline = vec3_list(j["spline"], path, where + ": /spline");
    if (j.contains("carrot")) {
      if (j["carrot"].is_null())
        s.carrot.reset();
      else
        s.carrot = vec3(j["carrot"], path, where + ": /carrot");
    }
    if (j.contains("frontiers")) {
      s.frontiers.clear();
      const Json& fr = j["frontiers"];
      if (!fr.is_null() && !fr.is_array())
        throw InputError(path + ": " + where + ": /frontiers: expected an array");
      for (size_t i = 0; fr.is_array() && i < fr.size(); ++i) {
        const std::string w = where + ": /frontiers/" + std::to_string(i);
        PlannerSnapshot::Frontier f;
        if (fr[i].is_array()) {  // a bare point list
          f.points = vec3_list(fr[i], path, w);
        } else if (fr[i].is_object()) {
          if (fr[i].contains("points")) f.points = vec3_list(fr[i]["points"], path, w + "/points");
          if (fr[i].contains("size") && fr[i]["size"].is_number())
            f.size = fr[i]["size"].get<double>();
          if (fr[i].contains("centroid")) f.centroid = vec3(fr[i]["centroid"], path, w);
        } else {
          throw InputError(path + ": " + w + ": expected an object or a point list");
        }
        if (!fr[i].is_object() || !fr[i].contains("centroid")) {
          P3 c{0, 0, 0};
          for (const auto& p : f.points)
            for (int a = 0; a < 3; ++a) c[size_t(a)] += p[size_t(a)] / double(f.points.size());
          f.centroid = c;
        }
        if (f.size == 0) f.size = static_cast<double>(f.points.size());
        s.frontiers.push_back(std::move(f));
      }
    }
    out.push_back(s);
    prev = std::move(s);
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.t < b.t; });
  return out;
}

std::vector<PlannerSnapshot> read_planner_csv(const std::string& path) {
  // t,kind,id,x,y,z : kind is path|spline|carrot|frontier; id orders points of a path and names
  // the cluster of a frontier point. Rows sharing t form one snapshot.
  const std::string text = slurp(path, "planner diagnostics CSV t,kind,id,x,y,z");
  std::istringstream in(text);
  std::string line;
  size_t lineno = 0;
  std::vector<std::string> names;
  std::map<double, PlannerSnapshot> snaps;
  std::map<double, std::map<long, PlannerSnapshot::Frontier>> fronts;
  int it = -1, ik = -1, ii = -1, ixx = -1;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    auto cells = split(line, ',');
    if (names.empty()) {
      names = cells;
      for (size_t i = 0; i < names.size(); ++i) {
        if (names[i] == "t") it = int(i);
        if (names[i] == "kind") ik = int(i);
        if (names[i] == "id") ii = int(i);
        if (names[i] == "x") ixx = int(i);
      }
      if (it < 0 || ik < 0 || ixx < 0 || size_t(ixx) + 2 >= names.size() ||
          names[size_t(ixx) + 1] != "y" || names[size_t(ixx) + 2] != "z")
        throw InputError(path + ": line 1: expected the header t,kind,id,x,y,z");
      continue;
    }
    const std::string where = path + ": line " + std::to_string(lineno) + ": ";
    if (cells.size() != names.size())
      throw InputError(where + "expected " + std::to_string(names.size()) + " fields");
    double t, x, y, z, id = 0;
    if (!parse_number(cells[size_t(it)], t) || !parse_number(cells[size_t(ixx)], x) ||
        !parse_number(cells[size_t(ixx) + 1], y) || !parse_number(cells[size_t(ixx) + 2], z) ||
        (ii >= 0 && !parse_number(cells[size_t(ii)], id)))
      throw InputError(where + "expected numbers in t, id, x, y, z");
    const std::string& kind = cells[size_t(ik)];
    auto& s = snaps[t];
    s.t = t;
    const P3 p{x, y, z};
    if (kind == "path")
      s.path.push_back(p);
    else if (kind == "spline")
      s.spline.push_back(p);
    else if (kind == "carrot")
      s.carrot = p;
    else if (kind == "frontier")
      fronts[t][std::lround(std::isfinite(id) ? id : 0)].points.push_back(p);
    else
      throw InputError(where + "kind: expected path, spline, carrot or frontier, got '" + kind +
                       "'");
  }
  std::vector<PlannerSnapshot> out;
  for (auto& [t, s] : snaps) {
    for (auto& [id, f] : fronts[t]) {
      P3 c{0, 0, 0};
      for (const auto& p : f.points)
        for (int a = 0; a < 3; ++a) c[size_t(a)] += p[size_t(a)] / double(f.points.size());
      f.centroid = c;
      f.size = double(f.points.size());
      s.frontiers.push_back(f);
    }
    out.push_back(s);
  }
  return out;
}

// ------------------------------------------------------------------ cave cache

std::string find_cached_cave(const std::string& preset, long seed) {
  std::vector<fs::path> dirs;
  if (const char* d = std::getenv("CAVERN_CACHE_DIR"); d && *d) {
    dirs.emplace_back(d);
    dirs.emplace_back(fs::path(d) / "caves");
  }
  if (const char* d = std::getenv("CAVERN_CAVE_CACHE"); d && *d) dirs.emplace_back(d);
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    dirs.emplace_back(fs::path(x) / "cavern" / "caves");
  if (const char* h = std::getenv("HOME"); h && *h)
    dirs.emplace_back(fs::path(h) / ".cache" / "cavern" / "caves");
  const std::string prefix = preset + "-" + std::to_string(seed);
  for (const auto& d : dirs) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) continue;
    std::vector<fs::path> hits;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string n = e.path().filename().string();
      if (e.path().extension() != ".ply" || n.rfind(prefix, 0) != 0) continue;
      // "<preset>-<seed>" must not match "<preset>-<seed>0...": next char is not a digit.
      const char next = n.size() > prefix.size() ? n[prefix.size()] : '.';
      if (std::isdigit(static_cast<unsigned char>(next))) continue;
      hits.push_back(e.path());
    }
    if (!hits.empty()) {
      std::sort(hits.begin(), hits.end());  // "<preset>-<seed>-vN": the newest version last
      return hits.back().string();
    }
  }
  return "";
}

// ------------------------------------------------------------------ RunData

RunData RunData::load(const std::string& dir_in) {
  RunData r;
  r.dir = dir_in;
  std::error_code ec;
  if (!fs::is_directory(dir_in, ec))
    throw InputError(dir_in + ": expected a run folder (written by cavern run)");
  const fs::path d(dir_in);
  r.summary = read_json_file((d / "summary.json").string());
  if (!r.summary.is_object())
    throw InputError((d / "summary.json").string() + ": expected a JSON object");
  r.scenario = read_json_file((d / "scenario.json").string());
  if (!r.scenario.is_object())
    throw InputError((d / "scenario.json").string() + ": expected a JSON object");
  r.ts = read_csv((d / "timeseries.csv").string());
  const auto& t = r.ts.col("t");
  const auto& x = r.ts.col("x");
  const auto& y = r.ts.col("y");
  const auto& z = r.ts.col("z");
  if (t.empty()) throw InputError(r.ts.file + ": expected at least one data row");
  for (size_t i = 1; i < t.size(); ++i)
    if (!(t[i] >= t[i - 1]))
      throw InputError(r.ts.file + ": line " + std::to_string(i + 2) +
                       ": column 't' must not decrease");
  auto opt = [&](const char* n) { return r.ts.find(n); };
  const auto *vx = opt("vx"), *vy = opt("vy"), *vz = opt("vz"), *sp = opt("speed");
  const auto *ro = opt("roll"), *pi = opt("pitch"), *ya = opt("yaw");
  const auto *vd = opt("vdes_speed"), *vs = opt("vsafe_speed"), *hT = opt("h_T"),
             *la = opt("lambda"), *ba = opt("backup_active"), *cd = opt("cloud_dist_m"),
             *cl = opt("clearance_m"), *co = opt("collided");
  r.samples_.resize(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    Sample& s = r.samples_[i];
    s.t = t[i];
    s.pos = {x[i], y[i], z[i]};
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(z[i]))
      throw InputError(r.ts.file + ": line " + std::to_string(i + 2) + ": expected finite x, y, z");
    if (vx && vy && vz) s.vel = {(*vx)[i], (*vy)[i], (*vz)[i]};
    s.speed = sp ? (*sp)[i] : std::hypot(s.vel[0], s.vel[1], s.vel[2]);
    if (ro) s.roll = (*ro)[i];
    if (pi) s.pitch = (*pi)[i];
    if (ya) s.yaw = (*ya)[i];
    if (vd) s.vdes_speed = (*vd)[i];
    if (vs) s.vsafe_speed = (*vs)[i];
    if (hT) s.h_T = (*hT)[i];
    if (la) s.lambda = (*la)[i];
    if (ba && std::isfinite((*ba)[i])) s.backup_active = static_cast<int>((*ba)[i]);
    if (cd) s.cloud_dist = (*cd)[i];
    if (cl) s.clearance = (*cl)[i];
    if (co) s.collided = (*co)[i] > 0.5;
  }

  // filter/trajectories.csv (optional)
  const fs::path traj = d / "filter" / "trajectories.csv";
  if (fs::exists(traj, ec)) {
    Table tt = read_csv(traj.string());
    const auto& tick = tt.col("tick");
    const auto& tt_t = tt.col("t");
    const auto& ts = tt.col("ts");
    const auto &px = tt.col("x"), &py = tt.col("y"), &pz = tt.col("z");
    const auto* lox = tt.find("lo_x");
    const auto *loy = tt.find("lo_y"), *loz = tt.find("lo_z"), *hix = tt.find("hi_x"),
               *hiy = tt.find("hi_y"), *hiz = tt.find("hi_z"), *hh = tt.find("h");
    double cur = std::numeric_limits<double>::quiet_NaN();
    for (size_t i = 0; i < tt.rows(); ++i) {
      if (!(tick[i] == cur)) {
        cur = tick[i];
        r.backup.push_back({});
        r.backup.back().t = tt_t[i];
      }
      BackupTrajectory::Point p;
      p.ts = ts[i];
      p.p = {px[i], py[i], pz[i]};
      p.lo = p.hi = p.p;
      if (lox && loy && loz && hix && hiy && hiz) {
        p.lo = {(*lox)[i], (*loy)[i], (*loz)[i]};
        p.hi = {(*hix)[i], (*hiy)[i], (*hiz)[i]};
      }
      if (hh) p.h = (*hh)[i];
      r.backup.back().points.push_back(p);
    }
    std::stable_sort(r.backup.begin(), r.backup.end(),
                     [](const auto& a, const auto& b) { return a.t < b.t; });
  }

  // planner diagnostics (optional)
  if (fs::exists(d / "planner.jsonl", ec)) {
    r.planner_file = (d / "planner.jsonl").string();
    r.planner = read_planner_jsonl(r.planner_file);
  } else if (fs::exists(d / "planner.csv", ec)) {
    r.planner_file = (d / "planner.csv").string();
    r.planner = read_planner_csv(r.planner_file);
  }

  // scans (optional): scan i was taken at i / rate_hz unless a "comment t <seconds>" says so.
  double rate = 10;
  if (r.scenario.contains("sensors") && r.scenario["sensors"].is_object()) {
    const Json& s = r.scenario["sensors"];
    if (s.contains("lidar") && s["lidar"].is_object() && s["lidar"].contains("rate_hz") &&
        s["lidar"]["rate_hz"].is_number())
      rate = std::max(1e-6, s["lidar"]["rate_hz"].get<double>());
  }
  const fs::path sd = d / "scans";
  if (fs::is_directory(sd, ec)) {
    for (const auto& e : fs::directory_iterator(sd, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("scan_", 0) != 0 || e.path().extension() != ".ply") continue;
      const std::string num = n.substr(5, n.size() - 9);
      char* end = nullptr;
      const long idx = std::strtol(num.c_str(), &end, 10);
      if (num.empty() || !end || *end) continue;
      ScanFile sf{static_cast<double>(idx) / rate, e.path().string()};
      std::ifstream in(sf.path, std::ios::binary);
      std::string l;
      for (int k = 0; k < 16 && std::getline(in, l); ++k) {
        if (l.rfind("end_header", 0) == 0) break;
        double tv;
        if (std::sscanf(l.c_str(), "comment t %lf", &tv) == 1 ||
            std::sscanf(l.c_str(), "comment t=%lf", &tv) == 1 ||
            std::sscanf(l.c_str(), "comment time %lf", &tv) == 1)
          sf.t = tv;
      }
      r.scans.push_back(sf);
    }
    std::sort(r.scans.begin(), r.scans.end(), [](const auto& a, const auto& b) {
      return a.t < b.t || (a.t == b.t && a.path < b.path);
    });
  }
  if (fs::exists(d / "map.bt", ec)) r.map_file = (d / "map.bt").string();
  return r;
}

double RunData::t_begin() const { return samples_.front().t; }
double RunData::t_end() const { return samples_.back().t; }

size_t RunData::index_at_or_before(double t) const {
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                             [](double v, const Sample& s) { return v < s.t; });
  if (it == samples_.begin()) return 0;
  return static_cast<size_t>(it - samples_.begin()) - 1;
}

Sample RunData::at(double t) const {
  const size_t i = index_at_or_before(t);
  if (i + 1 >= samples_.size() || t <= samples_[i].t) return samples_[i];
  const Sample& a = samples_[i];
  const Sample& b = samples_[i + 1];
  const double f = (b.t > a.t) ? std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
  Sample s = f < 0.5 ? a : b;
  s.t = t;
  for (size_t k = 0; k < 3; ++k) {
    s.pos[k] = lerp(a.pos[k], b.pos[k], f);
    s.vel[k] = lerp(a.vel[k], b.vel[k], f);
  }
  s.speed = lerp(a.speed, b.speed, f);
  s.collided = a.collided || b.collided;
  return s;
}

double RunData::heading(double t, double window_s) const {
  const size_t i1 = index_at_or_before(t);
  size_t i0 = index_at_or_before(t - window_s);
  double sx = 0, sy = 0;
  for (size_t i = i0; i <= i1; ++i) {
    const Sample& s = samples_[i];
    const double hs = std::hypot(s.vel[0], s.vel[1]);
    // Moving: follow the velocity; hovering: the body yaw.
    const double w = std::min(1.0, hs / 0.5);
    const double hv = std::atan2(s.vel[1], s.vel[0]);
    sx += w * std::cos(hv) + (1 - w) * std::cos(s.yaw);
    sy += w * std::sin(hv) + (1 - w) * std::sin(s.yaw);
  }
  if (std::hypot(sx, sy) < 1e-9) return samples_[i1].yaw;
  return std::atan2(sy, sx);
}

const BackupTrajectory* RunData::backup_at(double t) const {
  auto it = std::upper_bound(backup.begin(), backup.end(), t,
                             [](double v, const BackupTrajectory& b) { return v < b.t; });
  if (it == backup.begin()) return nullptr;
  return &*(it - 1);
}

const PlannerSnapshot* RunData::planner_at(double t) const {
  auto it = std::upper_bound(planner.begin(), planner.end(), t,
                             [](double v, const PlannerSnapshot& b) { return v < b.t; });
  if (it == planner.begin()) return nullptr;
  return &*(it - 1);
}

const ScanFile* RunData::scan_at(double t) const {
  auto it = std::upper_bound(scans.begin(), scans.end(), t,
                             [](double v, const ScanFile& b) { return v < b.t; });
  if (it == scans.begin()) return nullptr;
  return &*(it - 1);
}

namespace {
const Json* world_obj(const Json& sc) {
  if (!sc.contains("world") || !sc["world"].is_object()) return nullptr;
  return &sc["world"];
}
P3 transform_vec(const Json& sc, const char* key, P3 def) {
  const Json* w = world_obj(sc);
  if (!w || !w->contains("transform") || !(*w)["transform"].is_object()) return def;
  const Json& tr = (*w)["transform"];
  if (!tr.contains(key)) return def;
  const Json& v = tr[key];
  if (v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() && v[2].is_number())
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
  return def;
}
}  // namespace

P3 RunData::translation() const { return transform_vec(scenario, "translation", {0, 0, 0}); }
P3 RunData::rpy_deg() const { return transform_vec(scenario, "rpy_deg", {0, 0, 0}); }
double RunData::scale() const {
  const Json* w = world_obj(scenario);
  if (w && w->contains("transform") && (*w)["transform"].is_object() &&
      (*w)["transform"].contains("scale") && (*w)["transform"]["scale"].is_number())
    return (*w)["transform"]["scale"].get<double>();
  return 1.0;
}

bool RunData::has_world() const {
  const Json* w = world_obj(scenario);
  if (!w) return false;
  const bool mesh =
      w->contains("mesh") && (*w)["mesh"].is_string() && !(*w)["mesh"].get<std::string>().empty();
  const bool cave = w->contains("cave") && (*w)["cave"].is_object();
  return mesh || cave;
}

std::string RunData::mesh_path(const std::string& override_mesh) const {
  std::error_code ec;
  if (!override_mesh.empty()) {
    if (!fs::exists(override_mesh, ec)) throw InputError(override_mesh + ": mesh file not found");
    return override_mesh;
  }
  const std::string scfile = (fs::path(dir) / "scenario.json").string();
  const Json* w = world_obj(scenario);
  if (!w) return "";
  if (w->contains("mesh") && (*w)["mesh"].is_string() && !(*w)["mesh"].get<std::string>().empty()) {
    fs::path m = (*w)["mesh"].get<std::string>();
    if (m.is_relative()) m = fs::path(dir) / m;
    if (!fs::exists(m, ec))
      throw InputError(scfile + ": /world/mesh: mesh file " + m.string() +
                       " not found (pass --mesh FILE)");
    return m.string();
  }
  if (w->contains("cave") && (*w)["cave"].is_object()) {
    const Json& c = (*w)["cave"];
    const std::string preset =
        c.contains("preset") && c["preset"].is_string() ? c["preset"].get<std::string>() : "";
    const long seed =
        c.contains("seed") && c["seed"].is_number_integer() ? c["seed"].get<long>() : 1;
    if (preset.empty())
      throw InputError(scfile + ": /world/cave/preset: expected the cave preset name");
    std::string p = find_cached_cave(preset, seed);
    if (p.empty())
      throw InputError(scfile + ": /world/cave: no cached mesh " + preset + "-" +
                       std::to_string(seed) +
                       "*.ply in $CAVERN_CACHE_DIR or ~/.cache/cavern/caves (run the "
                       "scenario once, or pass --mesh FILE)");
    return p;
  }
  return "";
}

}  // namespace cavern::viewer
