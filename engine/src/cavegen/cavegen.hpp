// Deterministic cave generator: a signed-distance field of the free space, meshed with
// OpenVDB's level-set tools (OpenVDB stays inside the .cpp files of this folder).
//
// generate(preset, seed, "DIR/NAME.ply") writes three files, each to a temporary name that is
// then renamed, so a reader never sees a partial file:
//
//   NAME.ply   the mesh: binary little-endian PLY, "element vertex N" with float x, y, z and
//              "element face M" with "property list uchar int vertex_indices" (all triangles).
//              Watertight and closed: every edge is shared by exactly two triangles, each
//              edge appears once in each direction. The mesh encloses the free space (caves and
//              primitives alike are closed rooms; entrance and exit are marked, not cut open).
//              Orientation: counter-clockwise winding seen from the free space, i.e. the
//              right-hand normal (v1-v0)x(v2-v0) points INTO THE FREE SPACE, away from the rock
//              (towards the inside of the tunnel where the vehicle flies). Hence the signed
//              volume sum(v0 . (v1 x v2))/6 of a cave mesh is negative: -(free volume).
//              Vertices and triangles are sorted, so the bytes depend on preset and seed only
//              (not on the thread count).
//   NAME.json  sidecar: {preset, seed, generator_version, start:[x,y,z], start_yaw_deg,
//              exit:[x,y,z], footprint:{min:[x,y],max:[x,y],size:[sx,sy]}, bbox:{min,max},
//              tunnel_length_m, min_width_m, max_width_m, height_m, voxel_size_m, triangles,
//              vertices, free:{file, voxel_size_m, clearance_m, count}, measured:{...},
//              slots:[{kind, a, b, width_m}], chambers:[{centre, width_m}], counts:{...}}.
//              Units: metres, degrees; frame ENU (x east, y north, z up); yaw from +x, CCW.
//   NAME.free  the ground-truth free-space grid for the coverage metric (format below).
// The sidecar names are the output name with its ".ply" extension replaced (appended when the
// output does not end in ".ply").
//
// NAME.free format (all little-endian):
//   offset  0  char[12]   magic "CAVERNFREE1" followed by one NUL byte
//   offset 12  double[3]  origin: world position of the MIN CORNER of voxel (0,0,0)
//   offset 36  double     voxel size v (metres)
//   offset 44  uint32[3]  nx, ny, nz
//   offset 56  uint64     count of true voxels (a check on the mask)
//   offset 64  uint8[ceil(nx*ny*nz/8)]  bit mask; voxel (i,j,k) has linear index
//              n = i + nx*(j + ny*k) and is bit (n & 7) (LSB first) of byte n >> 3.
//   A voxel is true when its centre origin + v*(i+0.5, j+0.5, k+0.5) lies inside the free space
//   at least r = 0.25 m (the vehicle's collision radius) from the mesh, measured on the exact
//   signed distance of the written mesh.
#ifndef CAVERN_CAVEGEN_CAVEGEN_HPP
#define CAVERN_CAVEGEN_CAVEGEN_HPP

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cavern::cavegen {

using Vec3 = std::array<double, 3>;

// Figures of one generated world. "measured" values come from the written mesh (its exact
// signed distance field), not from the design parameters.
struct Result {
  std::string preset;
  uint64_t seed = 0;
  std::string ply_path, json_path, free_path;
  size_t triangles = 0;
  size_t vertices = 0;
  uint64_t ply_bytes = 0;
  double seconds = 0;  // wall time of generate()

  Vec3 start{};  // start position just inside the entrance (caves) or at the origin
  double start_yaw_deg = 0;
  Vec3 exit{};
  std::array<double, 2> footprint_min{}, footprint_max{};
  Vec3 bbox_min{}, bbox_max{};  // of the mesh

  double tunnel_length_m = 0;     // centreline length of all tunnels, pockets and slots
  double min_width_m = 0;         // measured: narrowest slot or pocket (horizontal)
  double max_width_m = 0;         // measured: widest chamber (min chord through its centre)
  double min_tunnel_width_m = 0;  // measured: narrowest main tunnel (slots excluded)
  double height_min_m = 0, height_median_m = 0, height_max_m = 0;  // measured tunnel heights
  double slot_max_clearance_m = 0;  // largest clearance in a slot's mid cross-section (< 0.45)
  size_t free_voxels = 0;
  double free_voxel_m = 0;
  bool entrance_to_exit = false;      // 6-connected through the free grid (clearance 0.25 m)
  bool passable_with_margin = false;  // ... through free voxels with clearance >= 0.45 m
  size_t slots = 0, pockets = 0, chambers = 0, dead_ends = 0, loops = 0, rocks = 0;
};

// Names of the presets: "paper", "small", "wall", "corridor", "box_room".
std::vector<std::string> presets();

// Generates `preset` with `seed` into out_ply (+ .json and .free beside it).
// Throws cavern::InputError on an unknown preset or an unwritable output path.
Result generate(const std::string& preset, uint64_t seed, const std::string& out_ply);

// "DIR/NAME.ply" -> "DIR/NAME" + ext (ext with its dot, e.g. ".json").
std::string sidecar_path(const std::string& out_ply, const std::string& ext);

// The ground-truth free-space grid (NAME.free). Throws cavern::InputError on a missing,
// truncated or malformed file.
struct FreeGrid {
  Vec3 origin{};  // min corner of voxel (0,0,0)
  double voxel = 0;
  uint32_t nx = 0, ny = 0, nz = 0;
  std::vector<uint8_t> bits;  // bit mask as in the file

  size_t size() const { return size_t(nx) * ny * nz; }
  size_t index(uint32_t i, uint32_t j, uint32_t k) const {
    return size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * k);
  }
  bool free(size_t n) const { return (bits[n >> 3] >> (n & 7)) & 1u; }
  bool free(uint32_t i, uint32_t j, uint32_t k) const { return free(index(i, j, k)); }
  void set(size_t n, bool v);
  Vec3 centre(uint32_t i, uint32_t j, uint32_t k) const;
  // Voxel containing world point p; false when p is outside the grid.
  bool voxel_of(const Vec3& p, std::array<uint32_t, 3>& ijk) const;
  bool free_at(const Vec3& p) const;       // voxel containing p is true (false outside the grid)
  size_t count() const;                    // number of true voxels
  std::vector<Vec3> free_centres() const;  // centres of the true voxels, in index order
};

FreeGrid load_free_grid(const std::string& path);
void save_free_grid(const FreeGrid& grid, const std::string& path);  // temp name + rename

// A plain indexed triangle mesh; read_ply reads the binary PLY this generator writes
// (float or double x,y,z; uchar/int or uint list) and throws cavern::InputError otherwise.
struct Mesh {
  std::vector<float> xyz;      // 3 per vertex
  std::vector<uint32_t> tris;  // 3 per triangle
  size_t vertex_count() const { return xyz.size() / 3; }
  size_t triangle_count() const { return tris.size() / 3; }
};
Mesh read_ply(const std::string& path);
void write_ply(const Mesh& mesh, const std::string& path, const std::string& comment);
void write_obj(const Mesh& mesh, const std::string& path, const std::string& comment);

}  // namespace cavern::cavegen

#endif  // CAVERN_CAVEGEN_CAVEGEN_HPP
