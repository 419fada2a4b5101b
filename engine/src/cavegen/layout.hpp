// Internal: the cave's design (tunnel graph, chambers, slots, rocks) and its signed-distance
// field. No OpenVDB here. The field is negative in free space, positive in rock.
#ifndef CAVERN_CAVEGEN_LAYOUT_HPP
#define CAVERN_CAVEGEN_LAYOUT_HPP

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cavegen/cavegen.hpp"

namespace cavern::cavegen::detail {

// A horizontal rounded-rectangle tube between a and b (xy), with floor, height and half width
// interpolated linearly along it. Tunnels, pockets, slots and chambers are all made of these.
struct Seg {
  double ax, ay, bx, by;
  double fa, fb;           // floor z at a, b
  double ha, hb;           // height at a, b
  double wa, wb;           // half width at a, b
  double rc_abs, rc_frac;  // corner radius = min(rc_abs, rc_frac * min(half width, half height))
  double inv_len2;         // 1/|b-a|^2 in xy (0 for a point)
  int group;               // segments of one group are unioned with a hard min
};

struct Rock {  // a sphere of rock carved back into the free space (a protrusion)
  double x, y, z, r;
};

struct Box {  // free space of a primitive: an axis-aligned room
  Vec3 lo, hi;
};

struct Slot {
  std::string kind;  // "throat" (a constriction on a loop tunnel) or "pocket" (narrow dead end)
  Vec3 a, b;         // axis end points at mid-height
  double width;      // design width
  double floor, height;
};

struct Chamber {
  Vec3 centre;   // at mid-height
  double width;  // design width (2 x radius)
};

struct Probe {  // a tunnel cross-section to measure: point at mid-height, horizontal normal
  Vec3 p;
  double nx, ny;
};

struct Layout {
  std::string preset;
  uint64_t seed = 0;
  bool is_cave = false;
  std::vector<Seg> segs;
  std::vector<Rock> rocks;
  std::vector<Box> boxes;
  std::vector<Slot> slots;
  std::vector<Chamber> chambers;
  std::vector<Probe> probes;
  Vec3 start{}, exit{};
  double start_yaw_deg = 0;
  std::array<double, 2> fp_min{}, fp_max{};
  double z_lo = 0, z_hi = 0;  // vertical extent of the free space (with some slack)
  double voxel = 0.25, adaptivity = 0.0, free_voxel = 0.25;
  double grid_offset = 0;  // voxel (i,j,k) sits at world (i,j,k)*voxel + grid_offset
  double noise_scale = 0;  // 0 for primitives
  double nominal_height = 3.0;
  double tunnel_length = 0;
  size_t pockets = 0, dead_ends = 0, loops = 0;
};

// Throws cavern::InputError on an unknown preset.
Layout make_layout(const std::string& preset, uint64_t seed);
std::vector<std::string> preset_names();

// Leaf blocks (8^3 voxels, OpenVDB leaf-aligned: voxel (i,j,k) sits at world
// (i,j,k)*voxel + grid_offset)
// with their values: the field clamped to [-band, band], 512 per block in OpenVDB leaf order
// (offset = (x&7)<<6 | (y&7)<<3 | (z&7)). Blocks wholly deeper than the band are left out.
struct Blocks {
  std::vector<std::array<int32_t, 3>> origins;
  std::vector<float> values;
};
Blocks rasterise(const Layout& layout, double band);

// The field at one point (brute force over all primitives; for checks and probes).
double field(const Layout& layout, const Vec3& p);

}  // namespace cavern::cavegen::detail

#endif  // CAVERN_CAVEGEN_LAYOUT_HPP
