// Internal: the only door to OpenVDB (its headers stay in vdb.cpp).
#ifndef CAVERN_CAVEGEN_VDB_HPP
#define CAVERN_CAVEGEN_VDB_HPP

#include <memory>

#include "cavegen/cavegen.hpp"
#include "cavegen/layout.hpp"

namespace cavern::cavegen::detail {

// Builds a level-set FloatGrid from the blocks (negative = free space), fills the signs of
// the untouched interior, and meshes its zero crossing with tools::volumeToMesh. Quads are
// split into triangles; the result is not yet canonical (see cavegen.cpp).
Mesh mesh_blocks(const Blocks& blocks, double voxel, double offset, double band, double adaptivity);

// The exact signed distance to a closed mesh (tools::meshToSignedDistanceField): negative
// inside the enclosed (free) space. Values beyond the bands saturate at -in_band_m / +ex_band_m.
// Not thread-safe (one accessor).
class ExactSdf {
 public:
  ExactSdf(const Mesh& mesh, double voxel, double in_band_m, double ex_band_m);
  ~ExactSdf();
  ExactSdf(const ExactSdf&) = delete;
  ExactSdf& operator=(const ExactSdf&) = delete;
  double operator()(const Vec3& p) const;
  double in_band() const { return in_band_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double in_band_;
};

}  // namespace cavern::cavegen::detail

#endif  // CAVERN_CAVEGEN_VDB_HPP
