// Private pieces of World, each implemented in its own translation unit so that the heavy
// Bullet, FCL and assimp headers never meet (FACTS.md: one TU with all of them ~15 s, 650 MB).
#ifndef CAVERN_WORLD_WORLD_INTERNAL_HPP
#define CAVERN_WORLD_WORLD_INTERNAL_HPP

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "world/world.hpp"

namespace cavern::world_detail {

struct TriMesh {
  std::vector<double> vertices;  // 3 per vertex
  std::vector<int32_t> indices;  // 3 per triangle
};

// mesh_io.cpp (assimp). Reads every triangle of every mesh in the file, node transforms applied,
// in the file's own coordinates. Throws InputError "<path>: <reason>".
TriMesh read_mesh_file(const std::string& path);

// bullet_mesh.cpp. Keeps pointers into the TriMesh, which must outlive it and stay unchanged.
class BulletMesh {
 public:
  explicit BulletMesh(const TriMesh& mesh);
  ~BulletMesh();
  bool raycast(RayMethod method, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
               double max_range, RayHit* hit) const;
  size_t memory_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// fcl_mesh.cpp.
class FclMesh {
 public:
  explicit FclMesh(const TriMesh& mesh);
  ~FclMesh();
  double distance(const Eigen::Vector3d& p) const;
  bool sphere_collides(const Eigen::Vector3d& p, double r) const;
  void triangles_within(const Eigen::Vector3d& p, double r, std::vector<int32_t>& out) const;
  size_t memory_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cavern::world_detail

#endif  // CAVERN_WORLD_WORLD_INTERNAL_HPP
