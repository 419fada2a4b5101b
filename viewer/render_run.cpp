#include "viewer/render_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <unordered_map>

#include "core/errors.hpp"
#include "viewer/assets.hpp"
#include "viewer/font.hpp"
#include "viewer/image_io.hpp"
#include "viewer/render.hpp"
#include "viewer/run_data.hpp"
#include "viewer/scene.hpp"

namespace cavern::viewer {
namespace fs = std::filesystem;

namespace {

struct OverlayName {
  const char* name;
  unsigned bit;
};
constexpr OverlayName kOverlayNames[] = {
    {"mesh", kMesh},     {"grid", kGrid},     {"vehicle", kVehicle},     {"trail", kTrail},
    {"lidar", kLidar},   {"backup", kBackup}, {"boxes", kBoxes},         {"path", kPath},
    {"spline", kSpline}, {"carrot", kCarrot}, {"frontiers", kFrontiers}, {"map", kMap},
    {"free", kFree},     {"hud", kHud}};

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

V3 v3(const P3& p) { return {p[0], p[1], p[2]}; }

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

struct Bounds {
  V3 lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
  void add(const V3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool valid() const { return lo.x() <= hi.x(); }
};

// Everything loaded once per invocation and shared by the views.
struct Context {
  const RunData* run = nullptr;
  Renderer* r = nullptr;
  int mesh_id = -1;
  int mesh_lod_id = -1;  // decimated for the top view and the poster
  bool cull = false;
  Bounds world;  // mesh bounds, or the flown path
  double max_speed = 1;
  std::optional<MapLeaves> map;
  // The last scan read (consecutive frames share it).
  std::string scan_path;
  std::vector<float> scan_pts;
};

// Vertex clustering on a grid of `cell` metres: each vertex moves to the mean of its cell and
// triangles that collapse are dropped (winding of the survivors is kept). For the top view,
// where a cell smaller than a pixel is invisible anyway.
TriMesh decimate(const TriMesh& m, double cell) {
  struct Acc {
    double x = 0, y = 0, z = 0;
    int n = 0;
    uint32_t id = 0;
  };
  std::unordered_map<uint64_t, Acc> cells;
  std::vector<uint32_t> remap(m.vertices.size() / 3);
  auto key = [&](size_t v) {
    const auto q = [&](int a) {
      return uint64_t(int64_t(std::floor(m.vertices[3 * v + size_t(a)] / cell)) + (1 << 20)) &
             0x1FFFFF;
    };
    return q(0) | (q(1) << 21) | (q(2) << 42);
  };
  TriMesh out;
  for (size_t v = 0; v < remap.size(); ++v) {
    auto [it, fresh] = cells.try_emplace(key(v));
    Acc& a = it->second;
    if (fresh) a.id = uint32_t(cells.size() - 1);
    a.x += m.vertices[3 * v];
    a.y += m.vertices[3 * v + 1];
    a.z += m.vertices[3 * v + 2];
    ++a.n;
    remap[v] = a.id;
  }
  out.vertices.resize(3 * cells.size());
  for (const auto& [k, a] : cells) {
    out.vertices[3 * a.id] = float(a.x / a.n);
    out.vertices[3 * a.id + 1] = float(a.y / a.n);
    out.vertices[3 * a.id + 2] = float(a.z / a.n);
  }
  for (size_t i = 0; i + 2 < m.indices.size(); i += 3) {
    const uint32_t a = remap[m.indices[i]], b = remap[m.indices[i + 1]],
                   c = remap[m.indices[i + 2]];
    if (a == b || b == c || a == c) continue;
    out.indices.insert(out.indices.end(), {a, b, c});
  }
  return out;
}

const std::vector<float>& scan_points(Context& c, const ScanFile& s) {
  if (c.scan_path != s.path) {
    c.scan_pts = read_ply_points(s.path);
    c.scan_path = s.path;
  }
  return c.scan_pts;
}

void add_trail(Overlays& ov, const RunData& run, double t_to, double width, double max_speed,
               const Camera& cam, double t_from = -1e300) {
  std::vector<V3> pts;
  std::vector<Rgba> cols;
  const size_t i1 = run.index_at_or_before(t_to);
  const size_t i0 = run.index_at_or_before(t_from);
  // Decimate to ~4000 points for long runs.
  const size_t step = std::max<size_t>(1, (i1 - i0 + 1) / 4000);
  for (size_t i = i0; i <= i1; i += step) {
    const Sample s = run.at(run.ts.col("t")[i]);
    pts.push_back(v3(s.pos));
    cols.push_back(colormap_speed(s.speed / max_speed));
  }
  const Sample e = run.at(t_to);
  pts.push_back(v3(e.pos));
  cols.push_back(colormap_speed(e.speed / max_speed));
  add_ribbon(ov, pts, cols, width, cam);
}

void add_backup(Overlays& ov, const BackupTrajectory& b, unsigned ovl, double width,
                const Camera& cam) {
  if (b.points.empty()) return;
  const double tmax = std::max(1e-9, b.points.back().ts);
  std::vector<V3> pts;
  std::vector<Rgba> cols;
  for (const auto& p : b.points) {
    pts.push_back(v3(p.p));
    cols.push_back(colormap_backup(p.ts / tmax));
  }
  if (ovl & kBackup) add_ribbon(ov, pts, cols, width, cam);
  if (ovl & kBoxes)
    for (size_t i = 0; i < b.points.size(); ++i) {
      const auto& p = b.points[i];
      if (p.lo == p.hi) continue;
      add_wire_box(ov, v3(p.lo), v3(p.hi), with_alpha(cols[i], 170));
    }
}

void add_planner(Overlays& ov, const PlannerSnapshot& s, unsigned ovl, double width, double marker,
                 const Camera& cam) {
  auto pl = [&](const std::vector<P3>& p, Rgba c, double w) {
    std::vector<V3> pts;
    for (const auto& q : p) pts.push_back(v3(q));
    add_ribbon(ov, pts, std::vector<Rgba>{c}, w, cam);
  };
  if (ovl & kPath) {
    pl(s.path, {235, 235, 235, 230}, width * 0.6);
    for (const auto& q : s.path) add_sphere(ov, v3(q), marker * 0.25, {235, 235, 235, 255}, 3);
  }
  if (ovl & kSpline) pl(s.spline, {230, 60, 230, 255}, width);
  if ((ovl & kCarrot) && s.carrot) add_sphere(ov, v3(*s.carrot), marker * 0.6, {255, 140, 0, 255});
  if (ovl & kFrontiers)
    for (const auto& f : s.frontiers) {
      for (const auto& q : f.points)
        ov.points.push_back({{float(q[0]), float(q[1]), float(q[2])}, {40, 230, 90, 255}});
      add_sphere(ov, v3(f.centroid), marker * (0.4 + 0.1 * std::log1p(f.size)), {40, 230, 90, 200},
                 4);
    }
}

void add_map(Overlays& ov, const MapLeaves& m, unsigned ovl, const V3& centre, double radius,
             size_t budget) {
  auto pick = [&](const std::vector<MapLeaves::Leaf>& leaves, auto&& emit) {
    std::vector<const MapLeaves::Leaf*> near;
    for (const auto& l : leaves) {
      if (radius > 0) {
        const double dx = l.x - centre.x(), dy = l.y - centre.y(), dz = l.z - centre.z();
        if (dx * dx + dy * dy + dz * dz > radius * radius) continue;
      }
      near.push_back(&l);
    }
    const size_t step = std::max<size_t>(1, near.size() / std::max<size_t>(1, budget));
    for (size_t i = 0; i < near.size(); i += step) emit(*near[i]);
  };
  if (ovl & kMap)
    pick(m.occupied, [&](const MapLeaves::Leaf& l) {
      ov.cubes.push_back({{l.x, l.y, l.z}, l.size * 0.5f, {245, 210, 40, 255}});
    });
  if (ovl & kFree)
    pick(m.free_space, [&](const MapLeaves::Leaf& l) {
      ov.points.push_back({{l.x, l.y, l.z}, {120, 200, 255, 90}});
    });
}

void draw_hud(Image& img, const Sample& s, const RunData& run) {
  const int sc = std::max(1, img.height / 360);
  std::vector<std::pair<std::string, Rgba>> lines;
  const Rgba w{255, 255, 255, 255};
  lines.push_back({"t " + fmt("%.2f", s.t) + " s", w});
  lines.push_back({"speed " + fmt("%.2f", s.speed) + " m/s", w});
  if (std::isfinite(s.vdes_speed) || std::isfinite(s.vsafe_speed))
    lines.push_back(
        {"vdes " + fmt("%.2f", s.vdes_speed) + "  vsafe " + fmt("%.2f", s.vsafe_speed), w});
  lines.push_back({"h_T " + fmt("%.3f", s.h_T), s.h_T < 0 ? Rgba{255, 90, 90, 255} : w});
  lines.push_back({"lambda " + fmt("%.2f", s.lambda), w});
  if (std::isfinite(s.clearance))
    lines.push_back({"clearance " + fmt("%.2f", s.clearance) + " m", w});
  if (s.backup_active > 0) lines.push_back({"BACKUP", {255, 200, 40, 255}});
  if (s.collided) lines.push_back({"COLLIDED", {255, 60, 60, 255}});
  int wmax = 0;
  for (const auto& l : lines) wmax = std::max(wmax, text_width(l.first, sc));
  const int lh = text_height(sc) + 2 * sc;
  fill_rect(img, 4 * sc, 4 * sc, wmax + 8 * sc, int(lines.size()) * lh + 6 * sc, {0, 0, 0, 120});
  for (size_t i = 0; i < lines.size(); ++i)
    draw_text(img, 8 * sc, 8 * sc + int(i) * lh, lines[i].first, lines[i].second, sc);
  const std::string name = run.summary.value("scenario", std::string());
  if (!name.empty())
    draw_text(img, img.width - text_width(name, sc) - 8 * sc, 8 * sc, name, {220, 220, 220, 255},
              sc);
}

Camera chase_camera(const RunData& run, double t, const RenderOptions& o) {
  const Sample s = run.at(t);
  const double psi = run.heading(t);
  const V3 p = v3(s.pos), f(std::cos(psi), std::sin(psi), 0);
  Camera c;
  c.eye = p - o.chase_distance_m * f + V3(0, 0, o.chase_height_m);
  c.target = p + 1.5 * f;
  c.fov_y_deg = 70;
  c.near_m = 0.05;
  c.far_m = std::max(o.draw_distance_m * 1.5, 20.0);
  return c;
}

Camera top_camera(const Context& c, double aspect) {
  const Bounds& b = c.world;
  const V3 ctr = (b.lo + b.hi) / 2;
  const V3 ext = (b.hi - b.lo).cwiseMax(V3(1, 1, 1));
  Camera cam;
  cam.ortho = true;
  cam.eye = V3(ctr.x(), ctr.y(), b.hi.z() + 20);
  cam.target = V3(ctr.x(), ctr.y(), b.lo.z() - 1);
  cam.up = V3(0, 1, 0);
  cam.ortho_half_h = 0.53 * std::max(ext.y(), ext.x() / aspect);
  cam.near_m = 0.1;
  cam.far_m = ext.z() + 60;
  return cam;
}

double top_scale(const Camera& cam) { return cam.ortho_half_h * 2; }  // metres on screen height

std::vector<MeshDraw> mesh_draws(const Context& c, bool top, unsigned ovl, const RenderOptions& o) {
  std::vector<MeshDraw> d;
  if (c.mesh_id < 0 || !(ovl & kMesh)) return d;
  MeshDraw m;
  m.id = top && c.mesh_lod_id >= 0 ? c.mesh_lod_id : c.mesh_id;
  m.cull_back = c.cull;
  if (top) {
    m.colour = {225, 80, 65, 255};  // the paper's Fig. 6: the cave in red
    m.height_tint = 0.35;
    m.tint_z0 = c.world.lo.z();
    m.tint_z1 = c.world.hi.z();
  } else {
    m.colour = {170, 160, 150, 255};
    m.max_dist_m = o.draw_distance_m;
  }
  d.push_back(m);
  return d;
}

// One frame of the chase or top view.
void frame(Context& c, const std::string& view, double t, unsigned ovl, const RenderOptions& o,
           Image& img, RenderStats& st, double& render_ms) {
  const RunData& run = *c.run;
  const bool top = view == "top";
  const double aspect = double(o.width) / double(o.height);
  const Camera cam = top ? top_camera(c, aspect) : chase_camera(run, t, o);
  const Sample s = run.at(t);
  Overlays ov;
  ov.on_top = top;
  const double px = top ? top_scale(cam) / o.height : 0.0;  // metres per pixel (top)
  const double line_w = top ? std::max(3 * px, 0.04) : 0.05;
  if (ovl & kGrid) {
    const V3 ctr = top ? (c.world.lo + c.world.hi) / 2 : v3(s.pos);
    const double half = top ? 0.6 * (c.world.hi - c.world.lo).head<2>().maxCoeff() + 5 : 40.0;
    const double sp = top ? std::pow(10.0, std::floor(std::log10(std::max(half, 1.0)))) / 2 : 1.0;
    add_grid(ov, ctr.x() - half, ctr.x() + half, ctr.y() - half, ctr.y() + half, 0, sp,
             {110, 110, 120, 255});
  }
  if ((ovl & (kMap | kFree)) && c.map)
    add_map(ov, *c.map, ovl, v3(s.pos), top ? 0.0 : 20.0, top ? 300000 : 40000);
  if (ovl & kTrail) add_trail(ov, run, t, line_w, c.max_speed, cam);
  if ((ovl & kLidar) && !run.scans.empty())
    if (const ScanFile* sf = run.scan_at(t)) {
      const auto& pts = scan_points(c, *sf);
      const size_t n = pts.size() / 3;
      const size_t step = top ? std::max<size_t>(1, n / 60000) : 1;
      for (size_t i = 0; i < n; i += step) {
        const float* q = &pts[3 * i];
        const double u = std::clamp((q[2] - s.pos[2] + 3) / 6, 0.0, 1.0);
        Rgba col = colormap_speed(0.15 + 0.7 * u);
        ov.points.push_back({{q[0], q[1], q[2]}, {col.r, col.g, col.b, 255}});
      }
      ov.point_px = top ? 1.5f : std::max(2.0f, float(o.height) / 360.f);
    }
  if (ovl & (kBackup | kBoxes))
    if (const auto* b = run.backup_at(t)) add_backup(ov, *b, ovl, line_w * 0.8, cam);
  if (ovl & (kPath | kSpline | kCarrot | kFrontiers))
    if (const auto* p = run.planner_at(t))
      add_planner(ov, *p, ovl, line_w, top ? 8 * px : 0.3, cam);
  if (ovl & kVehicle) {
    const double arm = top ? std::max(0.25, 10 * px) : 0.25;
    add_quadrotor(ov, v3(s.pos), s.roll, s.pitch, s.yaw, arm,
                  s.collided ? Rgba{230, 40, 40, 255} : Rgba{40, 40, 48, 255});
  }
  LightParams light;
  if (!top) {
    light.headlight = 0.7;
    light.fog_start_m = 0.4 * o.draw_distance_m;
    light.fog_end_m = o.draw_distance_m;
  } else {
    light.headlight = 0.5;
    light.ambient = 0.45;
  }
  const auto t0 = Clock::now();
  c.r->render(cam, top ? Rgba{25, 25, 30, 255} : Rgba{18, 20, 26, 255}, mesh_draws(c, top, ovl, o),
              ov, light, img, &st);
  render_ms += ms_since(t0);
  if (ovl & kHud) draw_hud(img, s, run);
}

void draw_colorbar(Image& img, int x, int y, int w, int h, double vmax, int sc) {
  for (int i = 0; i < w; ++i) {
    const Rgba col = colormap_speed(double(i) / std::max(1, w - 1));
    for (int j = 0; j < h; ++j) img.set(x + i, y + j, col);
  }
  draw_text(img, x, y + h + 3 * sc, "0", {255, 255, 255, 255}, sc);
  const std::string mx = fmt("%.1f m/s", vmax);
  draw_text(img, x + w - text_width(mx, sc), y + h + 3 * sc, mx, {255, 255, 255, 255}, sc);
  draw_text(img, x, y - 10 * sc, "speed", {255, 255, 255, 255}, sc);
}

// RUN_DIR/poster.png: top-down, the whole run coloured by speed, collisions and the closest
// approach marked.
void poster(Context& c, const RenderOptions& o, const std::string& path, unsigned ovl) {
  const RunData& run = *c.run;
  const double aspect = double(o.width) / double(o.height);
  const Camera cam = top_camera(c, aspect);
  const double px = top_scale(cam) / o.height;
  Overlays ov;
  ov.on_top = true;
  if (ovl & kGrid) {
    const V3 ctr = (c.world.lo + c.world.hi) / 2;
    const double half = 0.6 * (c.world.hi - c.world.lo).head<2>().maxCoeff() + 5;
    const double sp = std::pow(10.0, std::floor(std::log10(std::max(half, 1.0)))) / 2;
    add_grid(ov, ctr.x() - half, ctr.x() + half, ctr.y() - half, ctr.y() + half, 0, sp,
             {90, 90, 100, 255});
  }
  if ((ovl & kMap) && c.map) add_map(ov, *c.map, kMap, V3(0, 0, 0), 0, 300000);
  add_trail(ov, run, run.t_end(), std::max(4 * px, 0.05), c.max_speed, cam);
  const auto& tcol = run.ts.col("t");
  // Start (green) and end (white).
  const Sample s0 = run.at(run.t_begin()), s1 = run.at(run.t_end());
  add_ring(ov, v3(s0.pos) + V3(0, 0, 0.1), V3::UnitZ(), 6 * px, 10 * px, {60, 220, 90, 255});
  add_ring(ov, v3(s1.pos) + V3(0, 0, 0.1), V3::UnitZ(), 6 * px, 10 * px, {250, 250, 250, 255});
  // Collisions: onsets of the collided flag.
  std::vector<Sample> hits;
  bool prev = false;
  for (size_t i = 0; i < tcol.size(); ++i) {
    const Sample s = run.at(tcol[i]);
    if (s.collided && !prev) hits.push_back(s);
    prev = s.collided;
  }
  for (const auto& h : hits) {
    add_ring(ov, v3(h.pos) + V3(0, 0, 0.2), V3::UnitZ(), 9 * px, 14 * px, {255, 30, 30, 255});
    add_sphere(ov, v3(h.pos) + V3(0, 0, 0.2), 4 * px, {255, 30, 30, 255}, 4);
  }
  // Closest approach: min ground-truth clearance, else min cloud distance.
  std::string which = "clearance_m";
  const std::vector<double>* dc = run.ts.find("clearance_m");
  auto has_finite = [](const std::vector<double>* v) {
    return v && std::any_of(v->begin(), v->end(), [](double x) { return std::isfinite(x); });
  };
  if (!has_finite(dc)) {
    dc = run.ts.find("cloud_dist_m");
    which = "cloud_dist_m";
  }
  std::optional<Sample> closest;
  double dmin = std::numeric_limits<double>::infinity();
  if (has_finite(dc))
    for (size_t i = 0; i < dc->size(); ++i)
      if (std::isfinite((*dc)[i]) && (*dc)[i] < dmin) {
        dmin = (*dc)[i];
        closest = run.at(tcol[i]);
      }
  if (closest)
    add_ring(ov, v3(closest->pos) + V3(0, 0, 0.3), V3::UnitZ(), 7 * px, 11 * px,
             {255, 60, 255, 255});
  LightParams light;
  light.headlight = 0.5;
  light.ambient = 0.45;
  Image img;
  RenderStats st;
  c.r->render(cam, {25, 25, 30, 255}, mesh_draws(c, true, ovl, o), ov, light, img, &st);
  const int sc = std::max(1, o.height / 400);
  // Labels.
  std::string title = run.summary.value("scenario", std::string("run"));
  if (run.summary.contains("variant") && run.summary["variant"].is_string())
    title += " / " + run.summary["variant"].get<std::string>();
  if (run.summary.contains("seed") && run.summary["seed"].is_number())
    title += "  seed " + std::to_string(run.summary["seed"].get<long>());
  std::vector<std::pair<std::string, Rgba>> lines;
  lines.push_back({title, {255, 255, 255, 255}});
  lines.push_back({"t " + fmt("%.1f", run.t_begin()) + " - " + fmt("%.1f", run.t_end()) + " s",
                   {220, 220, 220, 255}});
  lines.push_back({"collisions " + std::to_string(hits.size()),
                   hits.empty() ? Rgba{220, 220, 220, 255} : Rgba{255, 80, 80, 255}});
  if (closest)
    lines.push_back(
        {"closest " + which + " " + fmt("%.3f", dmin) + " m at t=" + fmt("%.1f", closest->t) + " s",
         {255, 120, 255, 255}});
  lines.push_back({"start o green, end o white", {200, 200, 200, 255}});
  const int lh = text_height(sc) + 3 * sc;
  int wmax = 0;
  for (const auto& l : lines) wmax = std::max(wmax, text_width(l.first, sc));
  fill_rect(img, 4 * sc, 4 * sc, wmax + 10 * sc, int(lines.size()) * lh + 8 * sc, {0, 0, 0, 140});
  for (size_t i = 0; i < lines.size(); ++i)
    draw_text(img, 9 * sc, 9 * sc + int(i) * lh, lines[i].first, lines[i].second, sc);
  const int bw = std::min(o.width / 3, 300 * sc), bh = 8 * sc;
  fill_rect(img, o.width - bw - 20 * sc, o.height - bh - 34 * sc, bw + 16 * sc, bh + 30 * sc,
            {0, 0, 0, 140});
  draw_colorbar(img, o.width - bw - 12 * sc, o.height - bh - 18 * sc, bw, bh, c.max_speed, sc);
  write_png(path, img);
}

}  // namespace

unsigned default_overlays(const std::string& view) {
  if (view == "top")
    return kMesh | kVehicle | kTrail | kMap | kPath | kSpline | kFrontiers | kLidar | kHud;
  if (view == "poster") return kMesh | kTrail | kMap;
  return kMesh | kVehicle | kTrail | kLidar | kBackup | kBoxes | kPath | kSpline | kCarrot |
         kFrontiers | kHud;
}

std::string overlay_names() {
  std::string s;
  for (const auto& n : kOverlayNames) s += (s.empty() ? "" : ", ") + std::string(n.name);
  return s;
}

unsigned parse_overlays(const std::string& spec, unsigned defaults) {
  if (spec.empty() || spec == "default") return defaults;
  unsigned out = 0;
  bool relative = false, first = true;
  size_t pos = 0;
  while (pos <= spec.size()) {
    const size_t comma = spec.find(',', pos);
    std::string item =
        spec.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    pos = comma == std::string::npos ? spec.size() + 1 : comma + 1;
    if (item.empty()) continue;
    char sign = 0;
    if (item[0] == '+' || item[0] == '-') {
      sign = item[0];
      item = item.substr(1);
      if (first) {
        out = defaults;
        relative = true;
      }
    }
    first = false;
    unsigned bit = 0;
    if (item == "all") {
      bit = ~0u;
    } else if (item == "none") {
      bit = 0;
      if (!sign) out = 0;
    } else if (item == "planner") {
      bit = kPath | kSpline | kCarrot | kFrontiers;
    } else {
      for (const auto& n : kOverlayNames)
        if (item == n.name) bit = n.bit;
      if (!bit)
        throw InputError("--overlays: unknown overlay '" + item + "' (expected all, none, " +
                         "default, planner, " + overlay_names() + ", optionally prefixed + or -)");
    }
    if (sign == '-')
      out &= ~bit;
    else
      out |= bit;
  }
  (void)relative;
  return out;
}

long frame_count(double from, double to, double fps) {
  return static_cast<long>(std::floor((to - from) * fps + 1e-9)) + 1;
}

RenderReport render_run(const std::string& run_dir, const RenderOptions& o) {
  RenderReport rep;
  const RunData run = RunData::load(run_dir);
  for (const auto& v : o.views)
    if (v != "chase" && v != "top" && v != "poster")
      throw InputError("--view: expected chase, top or poster, got '" + v + "'");
  if (!(o.fps > 0) || o.fps > 1000) throw InputError("--fps: expected a number in (0, 1000]");
  const double from = o.from.value_or(run.t_begin());
  const double to = o.to.value_or(run.t_end());
  if (!std::isfinite(from) || !std::isfinite(to) || to < from)
    throw InputError("--from/--to: expected from <= to (the run covers " +
                     fmt("%.3f", run.t_begin()) + " .. " + fmt("%.3f", run.t_end()) + " s)");
  const long n = frame_count(from, to, o.fps);
  const bool out_mp4 = ends_with(o.out, ".mp4"), out_png = ends_with(o.out, ".png");
  if ((out_mp4 || out_png) && o.views.size() != 1)
    throw InputError("--out " + o.out + ": one file needs exactly one --view");
  const bool any_frames = std::any_of(o.views.begin(), o.views.end(),
                                      [](const std::string& v) { return v != "poster"; });
  if (out_png && any_frames && n != 1)
    throw InputError("--out " + o.out + ": a PNG file holds one frame, the range gives " +
                     std::to_string(n) + " (use --at T, or --out DIR)");
  if (o.cull != "auto" && o.cull != "on" && o.cull != "off")
    throw InputError("--cull: expected auto, on or off");

  // Mesh and map.
  Context c;
  c.run = &run;
  const std::string mesh_file = run.mesh_path(o.mesh);
  TriMesh mesh;
  if (!mesh_file.empty()) {
    // The scenario's transform applies to --mesh too (it stands in for the scenario's file).
    mesh = load_mesh(mesh_file, run.translation(), run.rpy_deg(), run.scale());
    for (size_t i = 0; i < mesh.vertices.size(); i += 3)
      c.world.add(V3(mesh.vertices[i], mesh.vertices[i + 1], mesh.vertices[i + 2]));
    const V3 e = c.world.hi - c.world.lo;
    const double vol = std::abs(signed_volume(mesh)), box = e.x() * e.y() * e.z();
    c.cull = o.cull == "on" || (o.cull == "auto" && box > 0 && vol > 1e-3 * box);
  }
  const auto& tt = run.ts.col("t");
  double vmax = 0;
  for (size_t i = 0; i < tt.size(); ++i) {
    const Sample s = run.at(tt[i]);
    if (mesh_file.empty()) c.world.add(v3(s.pos));
    if (std::isfinite(s.speed)) vmax = std::max(vmax, s.speed);
  }
  if (mesh_file.empty()) {
    c.world.lo -= V3(5, 5, 0);
    c.world.hi += V3(5, 5, 0);
    c.world.lo.z() = std::min(c.world.lo.z(), 0.0);
  }
  c.max_speed = std::max(vmax, 0.1);
  unsigned all_ovl = 0;
  std::map<std::string, unsigned> ovl;
  for (const auto& v : o.views) {
    unsigned d = default_overlays(v);
    if (mesh_file.empty()) d = (d & ~kMesh) | kGrid;
    ovl[v] = parse_overlays(o.overlays, d);
    all_ovl |= ovl[v];
  }
  if ((all_ovl & (kMap | kFree)) && !run.map_file.empty())
    c.map = load_octomap(run.map_file, (all_ovl & kFree) != 0);

  Renderer r(o.width, o.height);
  c.r = &r;
  if (!mesh.indices.empty()) {
    c.mesh_id = r.add_mesh(mesh, 8.0);
    // Top view: cells of ~1 pixel; only worth it for big meshes.
    const bool want_top = std::any_of(o.views.begin(), o.views.end(),
                                      [](const std::string& v) { return v != "chase"; });
    if (want_top && mesh.triangles() > 20000) {
      const Camera tc = top_camera(c, double(o.width) / double(o.height));
      const double px = top_scale(tc) / o.height;
      TriMesh lod = decimate(mesh, px);
      if (!o.quiet)
        std::printf("render: top-view mesh %zu -> %zu triangles (%.2f m cells)\n", mesh.triangles(),
                    lod.triangles(), px);
      c.mesh_lod_id = r.add_mesh(lod, 32.0);
    }
  }
  mesh = TriMesh();

  const fs::path out_dir =
      (o.out.empty() || out_mp4 || out_png) ? fs::path(run_dir) / "render" : fs::path(o.out);
  const bool video = o.video && !out_png;
  if (video && !have_program("ffmpeg") && !o.quiet)
    std::fprintf(stderr, "render: ffmpeg not found, no MP4 (install: apt-get install ffmpeg)\n");

  for (const auto& view : o.views) {
    if (view == "poster") {
      const std::string p = out_png ? o.out : (fs::path(run_dir) / "poster.png").string();
      const auto t0 = Clock::now();
      poster(c, o, p, ovl[view]);
      rep.files.push_back(p);
      if (!o.quiet) std::printf("render: poster %s (%.0f ms)\n", p.c_str(), ms_since(t0));
      continue;
    }
    const bool write_frames = out_png || (o.frames && !out_mp4);
    const fs::path fdir = out_dir / view;
    std::error_code ec;
    if (write_frames && !out_png) {
      fs::create_directories(fdir, ec);
      if (ec) throw RuntimeError(fdir.string() + ": cannot create folder: " + ec.message());
    }
    std::unique_ptr<VideoWriter> vw;
    std::string vpath;
    if ((video || out_mp4) && have_program("ffmpeg")) {
      vpath = out_mp4 ? o.out : (out_dir / (view + ".mp4")).string();
      fs::create_directories(
          fs::path(vpath).parent_path().empty() ? fs::path(".") : fs::path(vpath).parent_path(),
          ec);
      vw = std::make_unique<VideoWriter>(vpath, o.width, o.height, o.fps);
    } else if (out_mp4) {
      throw RuntimeError("--out " + o.out + ": ffmpeg not found (install: apt-get install ffmpeg)");
    }
    Image img;
    double render_ms = 0, tris = 0;
    const auto t0 = Clock::now();
    for (long i = 0; i < n; ++i) {
      const double t = std::min(to, from + double(i) / o.fps);
      RenderStats st;
      frame(c, view, t, ovl[view], o, img, st, render_ms);
      tris += double(st.triangles_drawn);
      if (write_frames) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06ld.png", i);
        const std::string p = out_png ? o.out : (fdir / name).string();
        write_png(p, img);
        if (out_png || i == 0) rep.files.push_back(p);
      }
      if (vw) vw->add(img);
    }
    if (vw) {
      vw->close();
      rep.files.push_back(vpath);
    }
    const double total = ms_since(t0);
    rep.frames += n;
    rep.render_ms_per_frame = render_ms / double(n);
    rep.total_ms_per_frame = total / double(n);
    rep.triangles_per_frame = tris / double(n);
    if (!o.quiet)
      std::printf(
          "render: %s: %ld frame%s %dx%d in %.2f s (%.1f ms/frame, GL %.1f ms, %.0f triangles "
          "drawn/frame)%s%s%s%s\n",
          view.c_str(), n, n == 1 ? "" : "s", o.width, o.height, total / 1000,
          rep.total_ms_per_frame, rep.render_ms_per_frame, rep.triangles_per_frame,
          write_frames ? " -> " : "",
          write_frames ? (out_png ? o.out : (fdir / "frame_*.png").string()).c_str() : "",
          vw ? " + " : "", vpath.c_str());
  }
  return rep;
}

}  // namespace cavern::viewer
