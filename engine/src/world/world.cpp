// World: loading, transform, validation, the process-wide cache. Heavy library headers live
// in mesh_io.cpp (assimp), bullet_mesh.cpp (Bullet) and fcl_mesh.cpp (FCL).
#include "world/world.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <list>
#include <map>
#include <mutex>
#include <sstream>

#include "core/errors.hpp"
#include "world/world_internal.hpp"

namespace cavern {

using world_detail::BulletMesh;
using world_detail::FclMesh;
using world_detail::TriMesh;

Eigen::Isometry3d MeshTransform::rigid() const {
  const double k = M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy_deg.z() * k, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy_deg.y() * k, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy_deg.x() * k, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = translation;
  return T;
}

struct World::Impl {
  std::string source;
  TriMesh mesh;
  Eigen::AlignedBox3d box;
  WorldStats stats;
  std::unique_ptr<BulletMesh> bullet;
  // The FCL model is built in the background after load returns (it takes ~5x longer than
  // Bullet's BVH, and only the monitor needs it); the first FCL query waits for it.
  std::shared_future<std::shared_ptr<FclMesh>> fcl;
  const FclMesh& fcl_mesh() const { return *fcl.get(); }
};

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Drops zero-area and non-finite triangles and unused vertices' influence on the bounds.
void validate(const std::string& name, TriMesh& m, WorldStats& stats, Eigen::AlignedBox3d& box) {
  const size_t nv = m.vertices.size() / 3, nt = m.indices.size() / 3;
  if (nt == 0) throw InputError(name + ": mesh has no triangles");
  std::vector<int32_t> kept;
  kept.reserve(m.indices.size());
  box.setEmpty();
  size_t dropped = 0;
  for (size_t t = 0; t < nt; ++t) {
    const int32_t* f = &m.indices[3 * t];
    bool ok = true;
    for (int k = 0; k < 3; ++k) ok = ok && f[k] >= 0 && size_t(f[k]) < nv;
    if (!ok)
      throw InputError(name + ": triangle " + std::to_string(t) +
                       " has a vertex index out of range");
    const Eigen::Map<const Eigen::Vector3d> a(&m.vertices[3 * size_t(f[0])]),
        b(&m.vertices[3 * size_t(f[1])]), c(&m.vertices[3 * size_t(f[2])]);
    if (!a.allFinite() || !b.allFinite() || !c.allFinite())
      throw InputError(name + ": triangle " + std::to_string(t) + " has a non-finite vertex");
    const double area2 = (b - a).cross(c - a).norm();
    if (!(area2 > 0)) {
      ++dropped;
      continue;
    }
    kept.insert(kept.end(), f, f + 3);
    box.extend(a);
    box.extend(b);
    box.extend(c);
  }
  if (kept.empty())
    throw InputError(name + ": mesh is degenerate: all " + std::to_string(nt) +
                     " triangles have zero area");
  stats.dropped_degenerate = dropped;
  m.indices.swap(kept);
  m.indices.shrink_to_fit();
}

std::unique_ptr<World::Impl> build(std::string name, TriMesh mesh, double read_s) {
  auto impl = std::make_unique<World::Impl>();
  impl->source = std::move(name);
  impl->stats.read_s = read_s;
  validate(impl->source, mesh, impl->stats, impl->box);
  impl->mesh = std::move(mesh);
  impl->stats.mesh_bytes =
      impl->mesh.vertices.size() * sizeof(double) + impl->mesh.indices.size() * sizeof(int32_t);
  World::Impl* raw = impl.get();
  impl->fcl = std::async(std::launch::async, [raw] {
                const auto t0 = std::chrono::steady_clock::now();
                auto f = std::make_shared<FclMesh>(raw->mesh);
                raw->stats.fcl_s = seconds_since(t0);
                raw->stats.fcl_bytes = f->memory_bytes();
                return f;
              }).share();
  const auto t0 = std::chrono::steady_clock::now();
  impl->bullet = std::make_unique<BulletMesh>(impl->mesh);
  impl->stats.bullet_s = seconds_since(t0);
  impl->stats.bullet_bytes = impl->bullet->memory_bytes();
  return impl;
}

struct Cache {
  std::mutex mutex;
  // Most recently used first; a few worlds at most (a paper cave is ~0.5 GB).
  std::list<std::pair<std::string, std::shared_future<std::shared_ptr<const World>>>> entries;
  static constexpr size_t kMaxEntries = 3;
};
Cache& cache() {
  static Cache c;
  return c;
}

}  // namespace

World::World(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
World::~World() = default;

std::shared_ptr<const World> World::from_triangles(std::vector<double> vertices,
                                                   std::vector<int32_t> indices,
                                                   const std::string& name) {
  if (vertices.size() % 3 || indices.size() % 3)
    throw InputError(name + ": vertex and index arrays must hold multiples of 3 numbers");
  TriMesh m{std::move(vertices), std::move(indices)};
  return std::shared_ptr<const World>(new World(build(name, std::move(m), 0.0)));
}

std::shared_ptr<const World> World::load(const std::string& path, const MeshTransform& tf) {
  namespace fs = std::filesystem;
  if (!(tf.scale > 0) || !std::isfinite(tf.scale))
    throw InputError(path + ": transform scale must be a positive number");
  if (!tf.translation.allFinite() || !tf.rpy_deg.allFinite())
    throw InputError(path + ": transform must be finite");
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": mesh file does not exist");
  const fs::path abs = fs::weakly_canonical(fs::absolute(path), ec);
  const auto mtime = fs::last_write_time(path, ec).time_since_epoch().count();
  const auto size = fs::file_size(path, ec);
  std::ostringstream key;
  key.precision(17);
  key << abs.string() << '\n'
      << mtime << '\n'
      << size << '\n'
      << tf.translation.transpose() << ' ' << tf.rpy_deg.transpose() << ' ' << tf.scale;

  std::promise<std::shared_ptr<const World>> promise;
  std::shared_future<std::shared_ptr<const World>> existing;
  bool found = false;
  {
    auto& c = cache();
    std::lock_guard<std::mutex> lock(c.mutex);
    for (auto it = c.entries.begin(); it != c.entries.end(); ++it) {
      if (it->first == key.str()) {
        c.entries.splice(c.entries.begin(), c.entries, it);
        existing = c.entries.front().second;
        found = true;
        break;
      }
    }
    if (!found) {
      c.entries.emplace_front(key.str(), promise.get_future().share());
      while (c.entries.size() > Cache::kMaxEntries) c.entries.pop_back();
    }
  }
  if (found) return existing.get();  // waits if another thread is still loading it
  try {
    const auto t0 = std::chrono::steady_clock::now();
    TriMesh mesh = world_detail::read_mesh_file(path);
    const Eigen::Matrix3d R = tf.rigid().linear();
    for (size_t i = 0; i < mesh.vertices.size(); i += 3) {
      Eigen::Map<Eigen::Vector3d> v(&mesh.vertices[i]);
      v = R * (tf.scale * v) + tf.translation;
    }
    auto w =
        std::shared_ptr<const World>(new World(build(path, std::move(mesh), seconds_since(t0))));
    promise.set_value(w);
    return w;
  } catch (...) {
    promise.set_exception(std::current_exception());
    auto& c = cache();
    std::lock_guard<std::mutex> lock(c.mutex);
    c.entries.remove_if([&](const auto& e) { return e.first == key.str(); });
    throw;
  }
}

void World::clear_cache() {
  auto& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.entries.clear();
}

size_t World::cache_size() {
  auto& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.entries.size();
}

const std::string& World::source() const { return impl_->source; }
size_t World::triangle_count() const { return impl_->mesh.indices.size() / 3; }
size_t World::vertex_count() const { return impl_->mesh.vertices.size() / 3; }
Eigen::AlignedBox3d World::bounds() const { return impl_->box; }
const WorldStats& World::stats() const {
  impl_->fcl.wait();  // fcl_s and fcl_bytes are written by the background build
  return impl_->stats;
}
size_t World::memory_bytes() const {
  const auto& s = stats();
  return s.mesh_bytes + s.bullet_bytes + s.fcl_bytes;
}
const std::vector<double>& World::vertices() const { return impl_->mesh.vertices; }
const std::vector<int32_t>& World::indices() const { return impl_->mesh.indices; }

std::array<Eigen::Vector3d, 3> World::triangle(size_t i) const {
  const auto& V = impl_->mesh.vertices;
  const int32_t* f = &impl_->mesh.indices[3 * i];
  std::array<Eigen::Vector3d, 3> out;
  for (int k = 0; k < 3; ++k) out[k] = Eigen::Map<const Eigen::Vector3d>(&V[3 * size_t(f[k])]);
  return out;
}

double World::distance(const Eigen::Vector3d& p) const { return impl_->fcl_mesh().distance(p); }
bool World::sphere_collides(const Eigen::Vector3d& p, double r) const {
  return impl_->fcl_mesh().sphere_collides(p, r);
}
void World::triangles_within(const Eigen::Vector3d& p, double r, std::vector<int32_t>& out) const {
  impl_->fcl_mesh().triangles_within(p, r, out);
}

bool World::raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range,
                    RayHit* hit) const {
  return impl_->bullet->raycast(RayMethod::Fast, origin, dir, max_range, hit);
}
bool World::raycast_with(RayMethod method, const Eigen::Vector3d& origin,
                         const Eigen::Vector3d& dir, double max_range, RayHit* hit) const {
  return impl_->bullet->raycast(method, origin, dir, max_range, hit);
}

}  // namespace cavern
