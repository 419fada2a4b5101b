// Cave generator: layout -> rasterised SDF -> OpenVDB mesh -> canonical mesh, exact SDF of the
// written mesh -> free grid and measurements -> PLY, JSON and FREE files.
#include "cavegen/cavegen.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cavegen/layout.hpp"
#include "cavegen/vdb.hpp"
#include "core/errors.hpp"
#include "core/json_io.hpp"

namespace cavern::cavegen {
namespace {

constexpr double kFreeClearance = 0.25;    // vehicle collision radius
constexpr double kMarginClearance = 0.45;  // radius + the 0.2 m hard margin
constexpr const char* kVersion = "cavegen-1";

template <class T>
void put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

// Sort and merge vertices, drop degenerate triangles, rotate each triangle to start at its
// smallest index, sort triangles, drop unused vertices; orient normals into the free space.
Mesh canonical(const Mesh& in) {
  const size_t nv = in.vertex_count();
  std::vector<uint32_t> order(nv);
  for (uint32_t i = 0; i < nv; ++i) order[i] = i;
  auto pos = [&](uint32_t i) {
    return std::array<float, 3>{in.xyz[3 * i], in.xyz[3 * i + 1], in.xyz[3 * i + 2]};
  };
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto pa = pos(a), pb = pos(b);
    return pa != pb ? pa < pb : a < b;
  });
  std::vector<uint32_t> remap(nv);
  std::vector<std::array<float, 3>> verts;
  for (size_t k = 0; k < nv; ++k) {
    const auto p = pos(order[k]);
    if (verts.empty() || verts.back() != p) verts.push_back(p);
    remap[order[k]] = uint32_t(verts.size() - 1);
  }
  std::vector<std::array<uint32_t, 3>> tris;
  tris.reserve(in.triangle_count());
  for (size_t t = 0; t < in.triangle_count(); ++t) {
    std::array<uint32_t, 3> v{remap[in.tris[3 * t]], remap[in.tris[3 * t + 1]],
                              remap[in.tris[3 * t + 2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    tris.push_back(v);
  }
  // Orientation: normals into the enclosed free space => negative signed volume.
  double vol = 0;
  for (const auto& t : tris) {
    const auto &a = verts[t[0]], &b = verts[t[1]], &c = verts[t[2]];
    vol += double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
           double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
           double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0]);
  }
  if (vol > 0)
    for (auto& t : tris) std::swap(t[1], t[2]);
  for (auto& t : tris) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  std::sort(tris.begin(), tris.end());
  std::vector<uint32_t> used(verts.size(), 0);
  for (const auto& t : tris)
    for (uint32_t v : t) used[v] = 1;
  std::vector<uint32_t> renum(verts.size());
  Mesh out;
  uint32_t next = 0;
  for (size_t i = 0; i < verts.size(); ++i) {
    if (!used[i]) continue;
    renum[i] = next++;
    out.xyz.insert(out.xyz.end(), verts[i].begin(), verts[i].end());
  }
  out.tris.reserve(tris.size() * 3);
  for (const auto& t : tris)
    for (uint32_t v : t) out.tris.push_back(renum[v]);
  return out;
}

// March from p along unit dir until the exact SDF turns non-negative; distance to the wall.
double ray_to_wall(const detail::ExactSdf& f, const Vec3& p, const Vec3& dir, double max_t) {
  auto at = [&](double t) { return f({p[0] + dir[0] * t, p[1] + dir[1] * t, p[2] + dir[2] * t}); };
  double t = 0, prev = 0;
  double d = at(0);
  if (d >= 0) return 0;
  while (t < max_t) {
    prev = t;
    t += std::max(0.9 * -d, 0.01);
    d = at(t);
    if (d >= 0) break;
  }
  if (t >= max_t) return max_t;
  double lo = prev, hi = t;
  for (int i = 0; i < 30; ++i) {
    const double m = 0.5 * (lo + hi);
    (at(m) < 0 ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

double horizontal_width(const detail::ExactSdf& f, const Vec3& p, double nx, double ny) {
  const double n = std::hypot(nx, ny);
  return ray_to_wall(f, p, {nx / n, ny / n, 0}, 50) + ray_to_wall(f, p, {-nx / n, -ny / n, 0}, 50);
}

bool bfs_connected(const FreeGrid& g, const std::vector<uint8_t>& ok, size_t from, size_t to) {
  if (!ok[from] || !ok[to]) return false;
  std::vector<uint8_t> seen(ok.size(), 0);
  std::deque<size_t> q{from};
  seen[from] = 1;
  const size_t sx = 1, sy = g.nx, sz = size_t(g.nx) * g.ny;
  while (!q.empty()) {
    const size_t n = q.front();
    q.pop_front();
    if (n == to) return true;
    const uint32_t i = uint32_t(n % g.nx), j = uint32_t((n / g.nx) % g.ny), k = uint32_t(n / sz);
    const size_t nb[6] = {i > 0 ? n - sx : n, i + 1 < g.nx ? n + sx : n,
                          j > 0 ? n - sy : n, j + 1 < g.ny ? n + sy : n,
                          k > 0 ? n - sz : n, k + 1 < g.nz ? n + sz : n};
    for (size_t m : nb)
      if (ok[m] && !seen[m]) {
        seen[m] = 1;
        q.push_back(m);
      }
  }
  return false;
}

// Nearest voxel to p whose flag is set, searching a few voxels around; SIZE_MAX if none.
size_t nearest_set(const FreeGrid& g, const std::vector<uint8_t>& ok, const Vec3& p, int radius) {
  std::array<uint32_t, 3> c;
  if (!g.voxel_of(p, c)) return SIZE_MAX;
  size_t best = SIZE_MAX;
  double bd = 1e18;
  for (int dk = -radius; dk <= radius; ++dk)
    for (int dj = -radius; dj <= radius; ++dj)
      for (int di = -radius; di <= radius; ++di) {
        const long i = long(c[0]) + di, j = long(c[1]) + dj, k = long(c[2]) + dk;
        if (i < 0 || j < 0 || k < 0 || i >= long(g.nx) || j >= long(g.ny) || k >= long(g.nz))
          continue;
        const size_t n = g.index(uint32_t(i), uint32_t(j), uint32_t(k));
        const double d = double(di * di + dj * dj + dk * dk);
        if (ok[n] && d < bd) {
          bd = d;
          best = n;
        }
      }
  return best;
}

nlohmann::ordered_json v3(const Vec3& v) { return {v[0], v[1], v[2]}; }
double round_mm(double x) { return std::round(x * 1000.0) / 1000.0; }

}  // namespace

std::vector<std::string> presets() { return detail::preset_names(); }

std::string sidecar_path(const std::string& out_ply, const std::string& ext) {
  const std::string suffix = ".ply";
  if (out_ply.size() > suffix.size() &&
      out_ply.compare(out_ply.size() - suffix.size(), suffix.size(), suffix) == 0)
    return out_ply.substr(0, out_ply.size() - suffix.size()) + ext;
  return out_ply + ext;
}

Result generate(const std::string& preset, uint64_t seed, const std::string& out_ply) {
  const auto t0 = std::chrono::steady_clock::now();
  detail::Layout L = detail::make_layout(preset, seed);  // throws on an unknown preset
  {
    // Fail early on an unwritable destination.
    const std::string probe = unique_temp_path(out_ply);
    std::ofstream f(probe, std::ios::binary | std::ios::trunc);
    if (!f) throw InputError(located(out_ply, "", "cannot open for writing"));
    f.close();
    std::remove(probe.c_str());
  }
  Result R;
  R.preset = preset;
  R.seed = seed;
  R.ply_path = out_ply;
  R.json_path = sidecar_path(out_ply, ".json");
  R.free_path = sidecar_path(out_ply, ".free");

  const double band = 3.0 * L.voxel;
  const detail::Blocks blocks = detail::rasterise(L, band);
  const Mesh mesh =
      canonical(detail::mesh_blocks(blocks, L.voxel, L.grid_offset, band, L.adaptivity));
  if (mesh.triangle_count() == 0) throw RuntimeError("cavegen: " + preset + ": empty mesh");
  R.triangles = mesh.triangle_count();
  R.vertices = mesh.vertex_count();
  R.bbox_min = {1e30, 1e30, 1e30};
  R.bbox_max = {-1e30, -1e30, -1e30};
  for (size_t i = 0; i < mesh.vertex_count(); ++i)
    for (size_t a = 0; a < 3; ++a) {
      R.bbox_min[a] = std::min(R.bbox_min[a], double(mesh.xyz[3 * i + a]));
      R.bbox_max[a] = std::max(R.bbox_max[a], double(mesh.xyz[3 * i + a]));
    }

  // Exact distance to the written mesh; free grid and measurements on it.
  const detail::ExactSdf sdf(mesh, L.voxel, 0.75, 2 * L.voxel);
  FreeGrid fg;
  fg.voxel = L.free_voxel;
  fg.origin = {L.fp_min[0], L.fp_min[1], std::floor(L.z_lo / fg.voxel) * fg.voxel};
  fg.nx = uint32_t(std::ceil((L.fp_max[0] - L.fp_min[0]) / fg.voxel - 1e-9));
  fg.ny = uint32_t(std::ceil((L.fp_max[1] - L.fp_min[1]) / fg.voxel - 1e-9));
  fg.nz = uint32_t(std::ceil((L.z_hi - fg.origin[2]) / fg.voxel - 1e-9));
  fg.bits.assign((fg.size() + 7) / 8, 0);
  std::vector<uint8_t> free_ok(fg.size(), 0), margin_ok(fg.size(), 0);
  for (uint32_t k = 0; k < fg.nz; ++k)
    for (uint32_t j = 0; j < fg.ny; ++j)
      for (uint32_t i = 0; i < fg.nx; ++i) {
        const double d = sdf(fg.centre(i, j, k));
        const size_t n = fg.index(i, j, k);
        if (d <= -kFreeClearance) {
          fg.set(n, true);
          free_ok[n] = 1;
          ++R.free_voxels;
          if (d <= -kMarginClearance) margin_ok[n] = 1;
        }
      }
  R.free_voxel_m = fg.voxel;
  R.start = L.start;
  R.start_yaw_deg = L.start_yaw_deg;
  R.exit = L.exit;
  R.footprint_min = L.fp_min;
  R.footprint_max = L.fp_max;
  R.tunnel_length_m = L.tunnel_length;
  {
    const size_t a = nearest_set(fg, free_ok, L.start, 2), b = nearest_set(fg, free_ok, L.exit, 2);
    R.entrance_to_exit = a != SIZE_MAX && b != SIZE_MAX && bfs_connected(fg, free_ok, a, b);
    const size_t c = nearest_set(fg, margin_ok, L.start, 2),
                 e = nearest_set(fg, margin_ok, L.exit, 2);
    R.passable_with_margin = c != SIZE_MAX && e != SIZE_MAX && bfs_connected(fg, margin_ok, c, e);
  }

  // Widths and heights.
  nlohmann::ordered_json slots_j = nlohmann::ordered_json::array(),
                         chambers_j = nlohmann::ordered_json::array();
  R.min_width_m = 0;
  double slot_min = 1e9, slot_clear = 0;
  for (const auto& s : L.slots) {
    const double ux = s.b[0] - s.a[0], uy = s.b[1] - s.a[1];
    const double ul = std::hypot(ux, uy);
    const double nx = -uy / ul, ny = ux / ul;
    double wmin = 1e9, wmax = 0, cmax = 0;
    for (double t : {0.0, 0.5, 1.0}) {
      const Vec3 p{s.a[0] + ux * t, s.a[1] + uy * t, s.a[2]};
      const double w = horizontal_width(sdf, p, nx, ny);
      wmin = std::min(wmin, w);
      wmax = std::max(wmax, w);
    }
    const Vec3 m{0.5 * (s.a[0] + s.b[0]), 0.5 * (s.a[1] + s.b[1]), s.a[2]};
    for (double o = -0.7; o <= 0.7001; o += 0.05)
      for (double z = s.floor - 0.5; z <= s.floor + s.height + 0.5; z += 0.1)
        cmax = std::max(cmax, -sdf({m[0] + nx * o, m[1] + ny * o, z}));
    slot_min = std::min(slot_min, wmin);
    slot_clear = std::max(slot_clear, cmax);
    slots_j.push_back({{"kind", s.kind},
                       {"a", v3(s.a)},
                       {"b", v3(s.b)},
                       {"width_m", s.width},
                       {"measured_width_min_m", round_mm(wmin)},
                       {"measured_width_max_m", round_mm(wmax)},
                       {"measured_max_clearance_m", round_mm(cmax)}});
  }
  if (!L.slots.empty()) {
    R.min_width_m = slot_min;
    R.slot_max_clearance_m = slot_clear;
  }
  R.slots = L.slots.size();
  R.pockets = L.pockets;
  R.chambers = L.chambers.size();
  R.dead_ends = L.dead_ends;
  R.loops = L.loops;
  R.rocks = L.rocks.size();
  for (const auto& c : L.chambers) {
    double wmin = 1e9;
    for (int a = 0; a < 16; ++a) {
      const double th = a * 3.14159265358979323846 / 16;
      wmin = std::min(wmin, horizontal_width(sdf, c.centre, std::cos(th), std::sin(th)));
    }
    R.max_width_m = std::max(R.max_width_m, wmin);
    chambers_j.push_back(
        {{"centre", v3(c.centre)}, {"width_m", c.width}, {"measured_min_chord_m", round_mm(wmin)}});
  }
  std::vector<double> heights, widths;
  for (const auto& p : L.probes) {
    if (sdf(p.p) >= -0.05) continue;  // inside a protrusion
    widths.push_back(horizontal_width(sdf, p.p, p.nx, p.ny));
    heights.push_back(ray_to_wall(sdf, p.p, {0, 0, 1}, 20) + ray_to_wall(sdf, p.p, {0, 0, -1}, 20));
  }
  if (!L.is_cave) {  // primitives: one probe at the start
    heights.push_back(ray_to_wall(sdf, L.start, {0, 0, 1}, 50) +
                      ray_to_wall(sdf, L.start, {0, 0, -1}, 50));
    widths.push_back(horizontal_width(sdf, L.start, 0, 1));
    R.min_width_m = R.max_width_m = widths.back();
  }
  if (!heights.empty()) {
    std::sort(heights.begin(), heights.end());
    R.height_min_m = heights.front();
    R.height_max_m = heights.back();
    R.height_median_m = heights[heights.size() / 2];
  }
  if (!widths.empty()) R.min_tunnel_width_m = *std::min_element(widths.begin(), widths.end());

  // Files.
  std::ostringstream comment;
  comment << "cavern " << kVersion << " preset=" << preset << " seed=" << seed;
  write_ply(mesh, out_ply, comment.str());
  save_free_grid(fg, R.free_path);
  nlohmann::ordered_json j;
  j["preset"] = preset;
  j["seed"] = seed;
  j["generator_version"] = kVersion;
  j["mesh"] = out_ply.substr(
      out_ply.find_last_of('/') == std::string::npos ? 0 : out_ply.find_last_of('/') + 1);
  j["start"] = v3(L.start);
  j["start_yaw_deg"] = L.start_yaw_deg;
  j["exit"] = v3(L.exit);
  j["footprint"] = {{"min", {L.fp_min[0], L.fp_min[1]}},
                    {"max", {L.fp_max[0], L.fp_max[1]}},
                    {"size", {L.fp_max[0] - L.fp_min[0], L.fp_max[1] - L.fp_min[1]}}};
  j["bbox"] = {{"min", v3(R.bbox_min)}, {"max", v3(R.bbox_max)}};
  j["tunnel_length_m"] = round_mm(L.tunnel_length);
  j["min_width_m"] = round_mm(R.min_width_m);
  j["max_width_m"] = round_mm(R.max_width_m);
  j["height_m"] = L.nominal_height;
  j["normals"] = "into free space (CCW seen from the free space); signed volume < 0";
  j["voxel_size_m"] = L.voxel;
  j["adaptivity"] = L.adaptivity;
  j["triangles"] = R.triangles;
  j["vertices"] = R.vertices;
  j["free"] = {{"file", R.free_path.substr(R.free_path.find_last_of('/') == std::string::npos
                                               ? 0
                                               : R.free_path.find_last_of('/') + 1)},
               {"voxel_size_m", fg.voxel},
               {"clearance_m", kFreeClearance},
               {"count", R.free_voxels}};
  j["measured"] = {{"min_slot_width_m", round_mm(R.min_width_m)},
                   {"max_chamber_width_m", round_mm(R.max_width_m)},
                   {"min_tunnel_width_m", round_mm(R.min_tunnel_width_m)},
                   {"height_min_m", round_mm(R.height_min_m)},
                   {"height_median_m", round_mm(R.height_median_m)},
                   {"height_max_m", round_mm(R.height_max_m)},
                   {"slot_max_clearance_m", round_mm(R.slot_max_clearance_m)},
                   {"entrance_to_exit", R.entrance_to_exit},
                   {"passable_with_margin_0_45", R.passable_with_margin}};
  j["counts"] = {{"slots", R.slots},         {"pockets", R.pockets}, {"chambers", R.chambers},
                 {"dead_ends", R.dead_ends}, {"loops", R.loops},     {"rocks", R.rocks}};
  j["slots"] = slots_j;
  j["chambers"] = chambers_j;
  write_file_atomic(R.json_path, j.dump(2) + "\n");
  {
    std::ifstream f(out_ply, std::ios::binary | std::ios::ate);
    R.ply_bytes = uint64_t(f.tellg());
  }
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

// ---------------------------------------------------------------------------------------------
// Free grid.

void FreeGrid::set(size_t n, bool v) {
  if (v)
    bits[n >> 3] = uint8_t(bits[n >> 3] | (1u << (n & 7)));
  else
    bits[n >> 3] = uint8_t(bits[n >> 3] & ~(1u << (n & 7)));
}

Vec3 FreeGrid::centre(uint32_t i, uint32_t j, uint32_t k) const {
  return {origin[0] + voxel * (i + 0.5), origin[1] + voxel * (j + 0.5),
          origin[2] + voxel * (k + 0.5)};
}

bool FreeGrid::voxel_of(const Vec3& p, std::array<uint32_t, 3>& ijk) const {
  const uint32_t dims[3] = {nx, ny, nz};
  for (size_t a = 0; a < 3; ++a) {
    const double f = std::floor((p[a] - origin[a]) / voxel);
    if (!(f >= 0 && f < double(dims[a]))) return false;
    ijk[a] = uint32_t(f);
  }
  return true;
}

bool FreeGrid::free_at(const Vec3& p) const {
  std::array<uint32_t, 3> c;
  return voxel_of(p, c) && free(c[0], c[1], c[2]);
}

size_t FreeGrid::count() const {
  size_t n = 0;
  for (uint8_t b : bits) n += size_t(__builtin_popcount(b));
  return n;
}

std::vector<Vec3> FreeGrid::free_centres() const {
  std::vector<Vec3> out;
  for (uint32_t k = 0; k < nz; ++k)
    for (uint32_t j = 0; j < ny; ++j)
      for (uint32_t i = 0; i < nx; ++i)
        if (free(i, j, k)) out.push_back(centre(i, j, k));
  return out;
}

void save_free_grid(const FreeGrid& g, const std::string& path) {
  std::string s;
  s.append("CAVERNFREE1", 11);
  s.push_back('\0');
  for (double o : g.origin) put(s, o);
  put(s, g.voxel);
  put(s, g.nx);
  put(s, g.ny);
  put(s, g.nz);
  put(s, uint64_t(g.count()));
  s.append(reinterpret_cast<const char*>(g.bits.data()), g.bits.size());
  write_file_atomic(path, s);
}

FreeGrid load_free_grid(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(located(path, "", "cannot open free-space grid"));
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (s.size() < 64 || std::memcmp(s.data(), "CAVERNFREE1\0", 12) != 0)
    throw InputError(located(path, "", "not a CAVERNFREE1 file"));
  FreeGrid g;
  std::memcpy(g.origin.data(), s.data() + 12, 24);
  std::memcpy(&g.voxel, s.data() + 36, 8);
  std::memcpy(&g.nx, s.data() + 44, 4);
  std::memcpy(&g.ny, s.data() + 48, 4);
  std::memcpy(&g.nz, s.data() + 52, 4);
  uint64_t count = 0;
  std::memcpy(&count, s.data() + 56, 8);
  if (!(g.voxel > 0) || g.nx == 0 || g.ny == 0 || g.nz == 0)
    throw InputError(located(path, "", "bad voxel size or dimensions"));
  const size_t bytes = (g.size() + 7) / 8;
  if (s.size() != 64 + bytes)
    throw InputError(located(
        path, "",
        "size " + std::to_string(s.size()) + " bytes, expected " + std::to_string(64 + bytes)));
  g.bits.assign(s.begin() + 64, s.end());
  if (g.count() != count) throw InputError(located(path, "", "voxel count does not match mask"));
  return g;
}

// ---------------------------------------------------------------------------------------------
// Mesh files.

void write_ply(const Mesh& m, const std::string& path, const std::string& comment) {
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\n";
  if (!comment.empty()) h << "comment " << comment << "\n";
  h << "element vertex " << m.vertex_count() << "\nproperty float x\nproperty float y\n"
    << "property float z\nelement face " << m.triangle_count()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string s = h.str();
  s.reserve(s.size() + m.xyz.size() * 4 + m.triangle_count() * 13);
  for (float v : m.xyz) put(s, v);
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    put(s, uint8_t(3));
    for (int a = 0; a < 3; ++a) put(s, int32_t(m.tris[3 * t + size_t(a)]));
  }
  write_file_atomic(path, s);
}

void write_obj(const Mesh& m, const std::string& path, const std::string& comment) {
  std::string s = "# " + comment + "\n";
  char buf[128];
  for (size_t i = 0; i < m.vertex_count(); ++i) {
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", double(m.xyz[3 * i]),
                  double(m.xyz[3 * i + 1]), double(m.xyz[3 * i + 2]));
    s += buf;
  }
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    std::snprintf(buf, sizeof buf, "f %u %u %u\n", m.tris[3 * t] + 1, m.tris[3 * t + 1] + 1,
                  m.tris[3 * t + 2] + 1);
    s += buf;
  }
  write_file_atomic(path, s);
}

Mesh read_ply(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(located(path, "", "cannot open mesh"));
  std::string line;
  auto bad = [&](const std::string& why) { return InputError(located(path, "", why)); };
  if (!std::getline(f, line) || line != "ply") throw bad("not a PLY file");
  size_t nv = 0, nf = 0;
  int vsize = 0;  // 4 float, 8 double
  int isize = 0;  // 4 int/uint
  bool in_vertex = false, in_face = false, binary_le = false;
  int vprops = 0;
  while (std::getline(f, line)) {
    std::istringstream ls(line);
    std::string w;
    ls >> w;
    if (w == "format") {
      std::string fmt;
      ls >> fmt;
      binary_le = fmt == "binary_little_endian";
    } else if (w == "element") {
      std::string name;
      size_t n = 0;
      ls >> name >> n;
      in_vertex = name == "vertex";
      in_face = name == "face";
      if (in_vertex)
        nv = n;
      else if (in_face)
        nf = n;
      else
        throw bad("unsupported element '" + name + "'");
    } else if (w == "property") {
      std::string type;
      ls >> type;
      if (in_vertex) {
        const int sz = type == "float" ? 4 : type == "double" ? 8 : 0;
        if (!sz || (vsize && sz != vsize)) throw bad("unsupported vertex property type");
        vsize = sz;
        ++vprops;
      } else if (in_face) {
        std::string ct, it;
        ls >> ct >> it;
        if (type != "list" || ct != "uchar" || (it != "int" && it != "uint"))
          throw bad("unsupported face property");
        isize = 4;
      }
    } else if (w == "end_header") {
      break;
    }
  }
  if (!binary_le) throw bad("only binary_little_endian PLY is supported");
  if (vprops != 3 || isize != 4) throw bad("expected vertex x,y,z and a face index list");
  Mesh m;
  m.xyz.resize(nv * 3);
  std::vector<char> vb(nv * 3 * size_t(vsize));
  if (!f.read(vb.data(), std::streamsize(vb.size()))) throw bad("truncated vertex data");
  for (size_t i = 0; i < nv * 3; ++i) {
    if (vsize == 4) {
      std::memcpy(&m.xyz[i], vb.data() + 4 * i, 4);
    } else {
      double d;
      std::memcpy(&d, vb.data() + 8 * i, 8);
      m.xyz[i] = float(d);
    }
  }
  m.tris.reserve(nf * 3);
  for (size_t t = 0; t < nf; ++t) {
    unsigned char c;
    if (!f.read(reinterpret_cast<char*>(&c), 1)) throw bad("truncated face data");
    if (c != 3) throw bad("face " + std::to_string(t) + " is not a triangle");
    uint32_t idx[3];
    if (!f.read(reinterpret_cast<char*>(idx), 12)) throw bad("truncated face data");
    for (uint32_t v : idx) {
      if (v >= nv) throw bad("face " + std::to_string(t) + " has an index out of range");
      m.tris.push_back(v);
    }
  }
  return m;
}

}  // namespace cavern::cavegen
