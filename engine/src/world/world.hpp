// The ground-truth world: one triangle mesh, placed by the scenario's transform, held as
// a Bullet BVH triangle shape (ray casting for the LIDAR) and an FCL BVHModel<OBBRSS>
// (exact distances and collisions for the ground-truth monitor).
//
// Worlds are immutable once loaded and safe to share between threads and runs: every const
// member function is thread-safe except raycast_with(RayMethod::CollisionWorld), which goes
// through btCollisionWorld::rayTest (not thread-safe in Debian's Bullet) and is serialised.
#ifndef CAVERN_WORLD_WORLD_HPP
#define CAVERN_WORLD_WORLD_HPP

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cavern {

// v_world = translation + R(rpy) * (scale * v_mesh), R = Rz(yaw) Ry(pitch) Rx(roll).
struct MeshTransform {
  Eigen::Vector3d translation{0, 0, 0};
  Eigen::Vector3d rpy_deg{0, 0, 0};
  double scale = 1;

  Eigen::Isometry3d rigid() const;  // rotation and translation (without the scale)
  bool operator==(const MeshTransform&) const = default;
};

// A ray-mesh hit: range along the unit direction (m), geometric normal, triangle index.
struct RayHit {
  double range = 0;
  Eigen::Vector3d normal{0, 0, 0};
  int triangle = -1;
};

// How a ray is cast. All three return the same closest hit (up to ~1e-12 m).
enum class RayMethod {
  Fast,            // ordered traversal of Bullet's quantized BVH with early-out; thread-safe
  PerformRaycast,  // btBvhTriangleMeshShape::performRaycast; thread-safe (read-only shape)
  CollisionWorld,  // btCollisionWorld::rayTest on a one-object world; serialised (baseline)
};

// Timings and sizes of a load (seconds, bytes).
struct WorldStats {
  double read_s = 0;              // assimp import and transform
  double bullet_s = 0;            // quantized BVH build
  double fcl_s = 0;               // BVHModel<OBBRSS> build (runs in the background after load)
  size_t mesh_bytes = 0;          // our vertex and index arrays
  size_t bullet_bytes = 0;        // BVH nodes (estimate from node counts)
  size_t fcl_bytes = 0;           // FCL model (estimate)
  size_t dropped_degenerate = 0;  // zero-area triangles removed at load
};

class World {
 public:
  // Loads a mesh file through assimp (PLY, OBJ, STL, glTF, COLLADA, ...), cached per process
  // by (absolute path, mtime, size, transform). Throws cavern::InputError
  // "<file>: <reason>" for a missing, unreadable, empty or degenerate mesh.
  static std::shared_ptr<const World> load(const std::string& path, const MeshTransform& tf = {});
  // Builds a world from triangles already in world coordinates (3 doubles per vertex, 3 indices
  // per triangle). `name` is used in error messages. Not cached.
  static std::shared_ptr<const World> from_triangles(std::vector<double> vertices,
                                                     std::vector<int32_t> indices,
                                                     const std::string& name = "<memory>");
  static void clear_cache();
  static size_t cache_size();

  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const std::string& source() const;
  size_t triangle_count() const;
  size_t vertex_count() const;
  Eigen::AlignedBox3d bounds() const;
  // Load statistics. Waits for the background FCL build (as does every FCL query below).
  const WorldStats& stats() const;
  size_t memory_bytes() const;  // mesh + Bullet + FCL estimate

  // Triangle i's corners in world coordinates.
  std::array<Eigen::Vector3d, 3> triangle(size_t i) const;
  const std::vector<double>& vertices() const;  // 3 per vertex
  const std::vector<int32_t>& indices() const;  // 3 per triangle

  // Exact distance from p to the mesh surface (FCL, unsigned). Thread-safe.
  double distance(const Eigen::Vector3d& p) const;
  // True if the ball of radius r around p touches the mesh surface (FCL collide()).
  bool sphere_collides(const Eigen::Vector3d& p, double r) const;
  // Indices of all triangles that the ball of radius r around p touches (FCL collide()).
  void triangles_within(const Eigen::Vector3d& p, double r, std::vector<int32_t>& out) const;

  // Closest hit of the ray origin + s * dir, 0 <= s <= max_range, dir a unit vector; the hit's
  // range is s in metres. Returns false on a miss. Thread-safe (RayMethod::Fast).
  bool raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range,
               RayHit* hit) const;
  bool raycast_with(RayMethod method, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    double max_range, RayHit* hit) const;

  struct Impl;

 private:
  explicit World(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cavern

#endif  // CAVERN_WORLD_WORLD_HPP
