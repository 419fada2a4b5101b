// Test helpers: independent checks on a generated mesh (edges, orientation, rays, distances).
#ifndef CAVERN_TESTS_CAVEGEN_MESH_CHECK_HPP
#define CAVERN_TESTS_CAVEGEN_MESH_CHECK_HPP

#include <string>
#include <vector>

#include "cavegen/cavegen.hpp"

namespace cavetest {

using cavern::cavegen::FreeGrid;
using cavern::cavegen::Mesh;
using cavern::cavegen::Vec3;

struct EdgeReport {
  size_t edges = 0;
  size_t not_two = 0;   // undirected edges not used by exactly two triangles
  size_t same_dir = 0;  // edges used twice in the same direction (inconsistent winding)
};
EdgeReport check_edges(const Mesh& m);
double signed_volume(const Mesh& m);  // sum v0.(v1 x v2)/6
std::string read_bytes(const std::string& path);

// Uniform xy grid of triangles for rays and distances.
class TriGrid {
 public:
  explicit TriGrid(const Mesh& m, double cell = 1.0);
  // Distance along unit dir to the first hit, or tmax.
  double ray(const Vec3& o, const Vec3& dir, double tmax) const;
  // Number of distinct triangles crossed by the ray up to tmax (parity = inside).
  size_t crossings(const Vec3& o, const Vec3& dir, double tmax) const;
  // Distance from p to the mesh, capped at rmax.
  double distance(const Vec3& p, double rmax) const;
  bool inside(const Vec3& p) const;  // odd number of crossings along a fixed skew direction
  Vec3 centroid(size_t t) const;
  Vec3 normal(size_t t) const;  // unit right-hand normal
  size_t triangles() const { return m_.triangle_count(); }

 private:
  const Mesh& m_;
  double cell_, x0_, y0_, x1_ = 0, y1_ = 0, z1_ = 0;
  int nx_, ny_;
  std::vector<std::vector<uint32_t>> cells_;
  bool tri_hit(uint32_t t, const Vec3& o, const Vec3& d, double& tt) const;
  double tri_dist(uint32_t t, const Vec3& p) const;
  template <class F>
  void march(const Vec3& o, const Vec3& dir, double tmax, F&& visit) const;
};

// 6-connected flood fill over voxels with ok[n] from the voxel nearest a (within 2 voxels).
bool connected(const FreeGrid& g, const std::vector<uint8_t>& ok, const Vec3& a, const Vec3& b);

}  // namespace cavetest

#endif
