// OpenVDB: level set from the rasterised blocks, volumeToMesh, meshToSignedDistanceField.
#include "cavegen/vdb.hpp"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <mutex>

namespace cavern::cavegen::detail {
namespace {
void init_once() {
  static std::once_flag flag;
  std::call_once(flag, [] { openvdb::initialize(); });
}
}  // namespace

Mesh mesh_blocks(const Blocks& blocks, double voxel, double offset, double band,
                 double adaptivity) {
  init_once();
  auto grid = openvdb::FloatGrid::create(float(band));
  auto xform = openvdb::math::Transform::createLinearTransform(voxel);
  xform->postTranslate(openvdb::Vec3d(offset, offset, offset));
  grid->setTransform(xform);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto& tree = grid->tree();
  for (size_t b = 0; b < blocks.origins.size(); ++b) {
    const auto& o = blocks.origins[b];
    auto* leaf = tree.touchLeaf(openvdb::Coord(o[0], o[1], o[2]));
    const float* src = blocks.values.data() + b * 512;
    for (openvdb::Index i = 0; i < 512; ++i) {
      const float v = src[i];
      if (std::abs(v) < float(band))
        leaf->setValueOn(i, v);
      else
        leaf->setValueOff(i, v < 0 ? -float(band) : float(band));
    }
  }
  openvdb::tools::signedFloodFill(tree);

  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, tris, quads, 0.0, adaptivity, true);

  Mesh m;
  m.xyz.reserve(points.size() * 3);
  for (const auto& p : points) {
    m.xyz.push_back(p.x());
    m.xyz.push_back(p.y());
    m.xyz.push_back(p.z());
  }
  m.tris.reserve(tris.size() * 3 + quads.size() * 6);
  for (const auto& t : tris) {
    m.tris.push_back(t[0]);
    m.tris.push_back(t[1]);
    m.tris.push_back(t[2]);
  }
  auto d2 = [&](uint32_t a, uint32_t b) {
    const auto d = points[a] - points[b];
    return double(d.lengthSqr());
  };
  for (const auto& q : quads) {
    // Split along the shorter diagonal; keep the quad's winding.
    if (d2(q[0], q[2]) <= d2(q[1], q[3])) {
      for (uint32_t v : {q[0], q[1], q[2], q[0], q[2], q[3]}) m.tris.push_back(v);
    } else {
      for (uint32_t v : {q[0], q[1], q[3], q[1], q[2], q[3]}) m.tris.push_back(v);
    }
  }
  return m;
}

struct ExactSdf::Impl {
  openvdb::FloatGrid::Ptr grid;
  openvdb::FloatGrid::ConstAccessor acc;
  explicit Impl(openvdb::FloatGrid::Ptr g) : grid(std::move(g)), acc(grid->getConstAccessor()) {}
};

ExactSdf::ExactSdf(const Mesh& mesh, double voxel, double in_band_m, double ex_band_m)
    : in_band_(in_band_m) {
  init_once();
  std::vector<openvdb::Vec3s> points(mesh.vertex_count());
  for (size_t i = 0; i < points.size(); ++i)
    points[i] = openvdb::Vec3s(mesh.xyz[3 * i], mesh.xyz[3 * i + 1], mesh.xyz[3 * i + 2]);
  std::vector<openvdb::Vec3I> tris(mesh.triangle_count());
  for (size_t i = 0; i < tris.size(); ++i)
    tris[i] = openvdb::Vec3I(mesh.tris[3 * i], mesh.tris[3 * i + 1], mesh.tris[3 * i + 2]);
  const std::vector<openvdb::Vec4I> quads;
  auto xform = openvdb::math::Transform::createLinearTransform(voxel);
  auto grid = openvdb::tools::meshToSignedDistanceField<openvdb::FloatGrid>(
      *xform, points, tris, quads, float(ex_band_m / voxel), float(in_band_m / voxel));
  impl_ = std::make_unique<Impl>(std::move(grid));
}

ExactSdf::~ExactSdf() = default;

double ExactSdf::operator()(const Vec3& p) const {
  const openvdb::Vec3d ip = impl_->grid->transform().worldToIndex(openvdb::Vec3d(p[0], p[1], p[2]));
  return double(openvdb::tools::BoxSampler::sample(impl_->acc, ip));
}

}  // namespace cavern::cavegen::detail
