// Bullet side of World: the quantized BVH triangle shape and three ways to cast a ray on it.
// Only this file includes Bullet headers.
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <btBulletCollisionCommon.h>

#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "world/world_internal.hpp"

static_assert(sizeof(btScalar) == 8,
              "cavern needs Bullet's double-precision build (bullet-float64)");

namespace cavern::world_detail {
namespace {

inline btVector3 bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d eig(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

// Closest-hit triangle callback: btTriangleRaycastCallback already rejects hits farther than
// m_hitFraction, so returning the new fraction keeps the closest one.
struct ClosestTriangle final : btTriangleRaycastCallback {
  ClosestTriangle(const btVector3& from, const btVector3& to)
      : btTriangleRaycastCallback(from, to, kF_None) {}
  btScalar reportHit(const btVector3& normal, btScalar fraction, int /*part*/,
                     int triangle) override {
    hit_normal = normal;
    hit_triangle = triangle;
    return fraction;
  }
  btVector3 hit_normal{0, 0, 0};
  int hit_triangle = -1;
};

struct ClosestWithTriangle final : btCollisionWorld::ClosestRayResultCallback {
  using ClosestRayResultCallback::ClosestRayResultCallback;
  btScalar addSingleResult(btCollisionWorld::LocalRayResult& r, bool normal_in_world) override {
    triangle = r.m_localShapeInfo ? r.m_localShapeInfo->m_triangleIndex : -1;
    return ClosestRayResultCallback::addSingleResult(r, normal_in_world);
  }
  int triangle = -1;
};

}  // namespace

struct BulletMesh::Impl {
  const TriMesh* mesh = nullptr;
  std::unique_ptr<btTriangleIndexVertexArray> iva;
  std::unique_ptr<btBvhTriangleMeshShape> shape;
  // Read-only view of the quantized BVH for the ordered traversal.
  const btQuantizedBvhNode* nodes = nullptr;
  int node_count = 0;
  double qmin[3] = {0, 0, 0};    // world point that quantizes to 0
  double qscale[3] = {1, 1, 1};  // quantized units per metre
  // The baseline: a one-object btCollisionWorld, built on first use, serialised.
  mutable std::mutex world_mutex;
  mutable std::unique_ptr<btDefaultCollisionConfiguration> config;
  mutable std::unique_ptr<btCollisionDispatcher> dispatcher;
  mutable std::unique_ptr<btDbvtBroadphase> broadphase;
  mutable std::unique_ptr<btCollisionWorld> world;
  mutable std::unique_ptr<btCollisionObject> object;

  bool fast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range,
            RayHit* hit) const;
};

BulletMesh::BulletMesh(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.mesh = &mesh;
  const int ntri = static_cast<int>(mesh.indices.size() / 3);
  const int nvert = static_cast<int>(mesh.vertices.size() / 3);
  // Bullet takes non-const pointers but only reads the arrays.
  m.iva = std::make_unique<btTriangleIndexVertexArray>(
      ntri, const_cast<int*>(mesh.indices.data()), int(3 * sizeof(int32_t)), nvert,
      const_cast<btScalar*>(mesh.vertices.data()), int(3 * sizeof(double)));
  m.shape = std::make_unique<btBvhTriangleMeshShape>(m.iva.get(), /*quantized=*/true,
                                                     /*buildBvh=*/true);
  btOptimizedBvh* bvh = m.shape->getOptimizedBvh();
  if (!bvh || !bvh->isQuantized()) throw std::runtime_error("Bullet did not build a quantized BVH");
  auto& arr = bvh->getQuantizedNodeArray();
  m.nodes = &arr[0];
  // Used nodes: the root's subtree (a leaf root has size 1).
  m.node_count = m.nodes[0].isLeafNode() ? 1 : m.nodes[0].getEscapeIndex();
  const unsigned short zero[3] = {0, 0, 0}, one[3] = {1, 1, 1};
  const btVector3 lo = bvh->unQuantize(zero), step = bvh->unQuantize(one) - lo;
  for (int a = 0; a < 3; ++a) {
    m.qmin[a] = lo[a];
    m.qscale[a] = 1.0 / step[a];
  }
}

BulletMesh::~BulletMesh() {
  if (impl_ && impl_->world && impl_->object)
    impl_->world->removeCollisionObject(impl_->object.get());
}

size_t BulletMesh::memory_bytes() const {
  return size_t(impl_->node_count) * sizeof(btQuantizedBvhNode) +
         impl_->shape->getOptimizedBvh()->getSubtreeInfoArray().size() * sizeof(btBvhSubtreeInfo);
}

// Ordered depth-first traversal of the quantized BVH, nearer child first, with the ray
// shortened to the closest hit found so far (Bullet's own walk tests every node the full-length
// ray overlaps). The slab tests run in quantized coordinates, where the node boxes live, with
// each box widened by one quantum; the triangle test is Bullet's btTriangleRaycastCallback.
bool BulletMesh::Impl::fast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range,
                            RayHit* hit) const {
  const btVector3 from = bt(o), to = bt(o + d * max_range);
  ClosestTriangle cb(from, to);
  double oq[3], inv[3];
  for (int a = 0; a < 3; ++a) {
    oq[a] = (o[a] - qmin[a]) * qscale[a];
    const double dq = d[a] * max_range * qscale[a];  // t in [0, 1] along the full segment
    inv[a] = std::fabs(dq) > 1e-300 ? 1.0 / dq : std::copysign(1e300, dq);
  }
  // Entry parameter of a node's box, or +inf if the ray misses it before tmax.
  auto enter = [&](const btQuantizedBvhNode& n, double tmax) {
    double t0 = 0, t1 = tmax;
    for (int a = 0; a < 3; ++a) {
      double lo = (double(n.m_quantizedAabbMin[a]) - 1.0 - oq[a]) * inv[a];
      double hi = (double(n.m_quantizedAabbMax[a]) + 1.0 - oq[a]) * inv[a];
      if (lo > hi) std::swap(lo, hi);
      t0 = lo > t0 ? lo : t0;
      t1 = hi < t1 ? hi : t1;
    }
    return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
  };
  const double* V = mesh->vertices.data();
  const int32_t* F = mesh->indices.data();
  struct Entry {
    int node;
    double t;
  };
  std::array<Entry, 256> stack;
  int sp = 0;
  int node = 0;
  if (enter(nodes[0], 1.0) == std::numeric_limits<double>::infinity()) return false;
  for (;;) {
    const btQuantizedBvhNode& n = nodes[node];
    bool descend = false;
    if (n.isLeafNode()) {
      const int tri = n.getTriangleIndex();
      btVector3 v[3];
      for (int k = 0; k < 3; ++k) {
        const double* p = V + 3 * size_t(F[3 * size_t(tri) + k]);
        v[k].setValue(p[0], p[1], p[2]);
      }
      cb.processTriangle(v, 0, tri);
    } else {
      const int left = node + 1;
      const int right = left + (nodes[left].isLeafNode() ? 1 : nodes[left].getEscapeIndex());
      const double tmax = cb.m_hitFraction;
      const double tl = enter(nodes[left], tmax), tr = enter(nodes[right], tmax);
      const bool hl = tl <= tmax, hr = tr <= tmax;
      if (hl && hr) {
        if (sp >= int(stack.size())) throw std::runtime_error("Bullet BVH deeper than 256 levels");
        if (tl <= tr) {
          stack[sp++] = {right, tr};
          node = left;
        } else {
          stack[sp++] = {left, tl};
          node = right;
        }
        descend = true;
      } else if (hl) {
        node = left;
        descend = true;
      } else if (hr) {
        node = right;
        descend = true;
      }
    }
    if (descend) continue;
    // Pop the next subtree that still starts before the closest hit.
    bool found = false;
    while (sp > 0) {
      const Entry e = stack[--sp];
      if (e.t <= cb.m_hitFraction) {
        node = e.node;
        found = true;
        break;
      }
    }
    if (!found) break;
  }
  if (cb.hit_triangle < 0) return false;
  if (hit) {
    hit->range = cb.m_hitFraction * max_range;
    hit->normal = eig(cb.hit_normal).normalized();
    hit->triangle = cb.hit_triangle;
  }
  return true;
}

bool BulletMesh::raycast(RayMethod method, const Eigen::Vector3d& origin,
                         const Eigen::Vector3d& dir, double max_range, RayHit* hit) const {
  auto& m = *impl_;
  if (!(max_range > 0)) return false;
  switch (method) {
    case RayMethod::Fast:
      return m.fast(origin, dir, max_range, hit);
    case RayMethod::PerformRaycast: {
      const btVector3 from = bt(origin), to = bt(origin + dir * max_range);
      ClosestTriangle cb(from, to);
      m.shape->performRaycast(&cb, from, to);
      if (cb.hit_triangle < 0) return false;
      if (hit) {
        hit->range = cb.m_hitFraction * max_range;
        hit->normal = eig(cb.hit_normal).normalized();
        hit->triangle = cb.hit_triangle;
      }
      return true;
    }
    case RayMethod::CollisionWorld: {
      std::lock_guard<std::mutex> lock(m.world_mutex);
      if (!m.world) {
        m.config = std::make_unique<btDefaultCollisionConfiguration>();
        m.dispatcher = std::make_unique<btCollisionDispatcher>(m.config.get());
        m.broadphase = std::make_unique<btDbvtBroadphase>();
        m.world = std::make_unique<btCollisionWorld>(m.dispatcher.get(), m.broadphase.get(),
                                                     m.config.get());
        m.object = std::make_unique<btCollisionObject>();
        m.object->setCollisionShape(m.shape.get());
        m.world->addCollisionObject(m.object.get());
        m.world->updateAabbs();
      }
      const btVector3 from = bt(origin), to = bt(origin + dir * max_range);
      ClosestWithTriangle cb(from, to);
      m.world->rayTest(from, to, cb);
      if (!cb.hasHit()) return false;
      if (hit) {
        hit->range = cb.m_closestHitFraction * max_range;
        hit->normal = eig(cb.m_hitNormalWorld).normalized();
        hit->triangle = cb.triangle;
      }
      return true;
    }
  }
  return false;
}

}  // namespace cavern::world_detail
