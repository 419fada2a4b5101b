// FCL side of World: one BVHModel<OBBRSS> for exact distances and collisions.
// Only this file includes FCL headers.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <limits>
#include <stdexcept>

#include "world/world_internal.hpp"

namespace cavern::world_detail {

struct FclMesh::Impl {
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> model;
  size_t triangles = 0;
};

FclMesh::FclMesh(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  const size_t nv = mesh.vertices.size() / 3, nt = mesh.indices.size() / 3;
  std::vector<fcl::Vector3d> points(nv);
  for (size_t i = 0; i < nv; ++i)
    points[i] = {mesh.vertices[3 * i], mesh.vertices[3 * i + 1], mesh.vertices[3 * i + 2]};
  std::vector<fcl::Triangle> tris(nt);
  for (size_t i = 0; i < nt; ++i)
    tris[i] = fcl::Triangle(size_t(mesh.indices[3 * i]), size_t(mesh.indices[3 * i + 1]),
                            size_t(mesh.indices[3 * i + 2]));
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  if (model->beginModel(int(nt), int(nv)) != fcl::BVH_OK ||
      model->addSubModel(points, tris) != fcl::BVH_OK || model->endModel() != fcl::BVH_OK)
    throw std::runtime_error("FCL could not build the mesh BVH");
  model->computeLocalAABB();
  impl_->model = std::move(model);
  impl_->triangles = nt;
}

FclMesh::~FclMesh() = default;

size_t FclMesh::memory_bytes() const {
  const auto& m = *impl_->model;
  return size_t(m.num_vertices) * sizeof(fcl::Vector3d) +
         size_t(m.num_tris) * sizeof(fcl::Triangle) +
         size_t(m.getNumBVs()) * sizeof(fcl::BVNode<fcl::OBBRSSd>) +
         size_t(m.num_tris) * sizeof(unsigned int);
}

double FclMesh::distance(const Eigen::Vector3d& p) const {
  // A point is a sphere of radius 0: FCL's sphere-triangle distance projects the centre.
  static const fcl::Sphered point(0.0);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = p;
  fcl::DistanceRequestd req;
  req.enable_nearest_points = false;
  req.rel_err = 0;
  req.abs_err = 0;
  fcl::DistanceResultd res;
  fcl::distance(&point, tf, impl_->model.get(), fcl::Transform3d::Identity(), req, res);
  return res.min_distance < 0 ? 0.0 : res.min_distance;
}

bool FclMesh::sphere_collides(const Eigen::Vector3d& p, double r) const {
  const fcl::Sphered ball(r);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = p;
  fcl::CollisionRequestd req(1, false);
  fcl::CollisionResultd res;
  fcl::collide(&ball, tf, impl_->model.get(), fcl::Transform3d::Identity(), req, res);
  return res.isCollision();
}

void FclMesh::triangles_within(const Eigen::Vector3d& p, double r,
                               std::vector<int32_t>& out) const {
  out.clear();
  const fcl::Sphered ball(r);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = p;
  fcl::CollisionRequestd req(impl_->triangles + 1, false);
  fcl::CollisionResultd res;
  fcl::collide(&ball, tf, impl_->model.get(), fcl::Transform3d::Identity(), req, res);
  const auto* model = impl_->model.get();
  for (size_t i = 0; i < res.numContacts(); ++i) {
    const auto& c = res.getContact(i);
    const int id = c.o1 == model ? c.b1 : c.b2;
    if (id >= 0) out.push_back(id);
  }
}

}  // namespace cavern::world_detail
