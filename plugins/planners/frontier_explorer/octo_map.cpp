#include "planners/frontier_explorer/octo_map.hpp"

#include <octomap/OcTree.h>
#include <time.h>

#include <cstdio>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <unordered_set>

namespace cavern::explore {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

namespace {
constexpr int32_t kOff = 32768;  // OctoMap's tree_max_val at depth 16
inline octomap::OcTreeKey to_okey(const GridKey& k) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(k.x + kOff),
                            static_cast<octomap::key_type>(k.y + kOff),
                            static_cast<octomap::key_type>(k.z + kOff));
}
inline GridKey from_okey(const octomap::OcTreeKey& k) {
  return {static_cast<int32_t>(k[0]) - kOff, static_cast<int32_t>(k[1]) - kOff,
          static_cast<int32_t>(k[2]) - kOff};
}
inline octomap::point3d pt(const double* p) {
  return octomap::point3d(static_cast<float>(p[0]), static_cast<float>(p[1]),
                          static_cast<float>(p[2]));
}
}  // namespace

struct OctoMapper::Impl {
  explicit Impl(double res) : tree(res) {}
  octomap::OcTree tree;
  octomap::KeyRay ray;
  octomap::KeySet free_set, occ_set, end_set;
  std::vector<GridKey> changed, changed_occ;
  // Cells known to be clamped free: a miss update on them is a no-op in OctoMap, so they are
  // skipped without the octree search. A cache only (cleared when it grows past its cap);
  // an occupied update removes its cell.
  std::unordered_set<octomap::OcTreeKey, octomap::OcTreeKey::KeyHash> saturated;
  size_t saturated_cap = 4000000;

  void collect_changes() {
    for (auto it = tree.changedKeysBegin(); it != tree.changedKeysEnd(); ++it) {
      GridKey g = from_okey(it->first);
      changed.push_back(g);
      const octomap::OcTreeNode* n = tree.search(it->first);
      if (n && tree.isNodeOccupied(n)) changed_occ.push_back(g);
    }
    tree.resetChangeDetection();
  }
};

OctoMapper::OctoMapper(const MapParams& p) : p_(p), impl_(std::make_unique<Impl>(p.resolution_m)) {
  if (p_.policy != "full" && p_.policy != "dedup" && p_.policy != "early")
    throw std::invalid_argument("unknown insert policy '" + p_.policy + "'");
  impl_->tree.setProbHit(p_.prob_hit);
  impl_->tree.setProbMiss(p_.prob_miss);
  impl_->tree.enableChangeDetection(true);
}

OctoMapper::~OctoMapper() = default;

double OctoMapper::resolution() const { return p_.resolution_m; }

InsertStats OctoMapper::insert(const cavern_scan& scan) {
  const double c0 = thread_cpu_s();
  InsertStats st;
  st.points = scan.count;
  st.misses = scan.miss_count;
  auto& tree = impl_->tree;
  const double maxr = p_.insert_max_range_m;

  if (p_.policy == "full") {
    octomap::Pointcloud cloud;
    cloud.reserve(scan.count);
    double o[3] = {0, 0, 0};
    for (size_t i = 0; i < scan.count; ++i) {
      cloud.push_back(pt(scan.points + 3 * i));
      for (int a = 0; a < 3; ++a) o[a] += scan.origins[3 * i + a];
    }
    if (scan.count > 0) {
      for (double& v : o) v /= static_cast<double>(scan.count);
      tree.insertPointCloud(cloud, pt(o), maxr, false, false);
    }
    st.rays = scan.count;
  } else {
    const bool early = p_.policy == "early";
    auto& free_set = impl_->free_set;
    auto& occ_set = impl_->occ_set;
    auto& end_set = impl_->end_set;
    free_set.clear();
    occ_set.clear();
    end_set.clear();
    auto trace = [&](const octomap::point3d& o, const octomap::point3d& e) {
      if (!tree.computeRayKeys(o, e, impl_->ray)) return;
      ++st.rays;
      if (early) {
        for (auto it = impl_->ray.rbegin(); it != impl_->ray.rend(); ++it)
          if (!free_set.insert(*it).second) break;
      } else {
        for (const auto& k : impl_->ray) free_set.insert(k);
      }
    };
    for (size_t i = 0; i < scan.count; ++i) {
      const octomap::point3d o = pt(scan.origins + 3 * i);
      octomap::point3d e = pt(scan.points + 3 * i);
      const double r = (e - o).norm();
      if (!(r > 1e-6)) continue;
      if (maxr <= 0 || r <= maxr) {
        octomap::OcTreeKey ek;
        if (!tree.coordToKeyChecked(e, ek)) continue;
        if (!occ_set.insert(ek).second) continue;  // one ray per distinct endpoint voxel
        trace(o, e);
      } else {
        e = o + (e - o) * static_cast<float>(maxr / r);
        octomap::OcTreeKey ek;
        if (!tree.coordToKeyChecked(e, ek)) continue;
        if (!end_set.insert(ek).second) continue;
        free_set.insert(ek);
        trace(o, e);
      }
    }
    if (p_.miss_range_m > 0) {
      const double mr = maxr > 0 ? std::min(maxr, p_.miss_range_m) : p_.miss_range_m;
      for (size_t i = 0; i < scan.miss_count; ++i) {
        const octomap::point3d o = pt(scan.miss_origins + 3 * i);
        const octomap::point3d d = pt(scan.miss_dirs + 3 * i);
        const octomap::point3d e = o + d * static_cast<float>(mr);
        octomap::OcTreeKey ek;
        if (!tree.coordToKeyChecked(e, ek)) continue;
        if (!end_set.insert(ek).second) continue;
        free_set.insert(ek);
        trace(o, e);
      }
    }
    auto& sat = impl_->saturated;
    if (sat.size() > impl_->saturated_cap) sat.clear();
    const float clamp_min = tree.getClampingThresMinLog();
    for (const auto& k : free_set) {
      if (occ_set.count(k) || sat.count(k)) continue;
      const octomap::OcTreeNode* n = tree.updateNode(k, false, false);
      ++st.free_cells;
      if (n && n->getLogOdds() <= clamp_min) sat.insert(k);
    }
    for (const auto& k : occ_set) {
      tree.updateNode(k, true, false);
      sat.erase(k);
      ++st.occ_cells;
    }
  }
  const size_t before = impl_->changed.size();
  impl_->collect_changes();
  st.changed = impl_->changed.size() - before;
  if (p_.policy == "full") st.free_cells = st.occ_cells = 0;  // not reported by OctoMap
  st.cpu_s = thread_cpu_s() - c0;
  return st;
}

std::vector<GridKey> OctoMapper::take_changed(std::vector<GridKey>* now_occupied) {
  std::vector<GridKey> out;
  out.swap(impl_->changed);
  if (now_occupied) now_occupied->swap(impl_->changed_occ);
  impl_->changed_occ.clear();
  return out;
}

CellState OctoMapper::state(const GridKey& k) const {
  const octomap::OcTreeNode* n = impl_->tree.search(to_okey(k));
  if (!n) return CellState::Unknown;
  return impl_->tree.isNodeOccupied(n) ? CellState::Occupied : CellState::Free;
}

bool OctoMapper::known(const Vec3& p) const {
  return impl_->tree.search(p[0], p[1], p[2]) != nullptr;
}

CellState OctoMapper::state_at(const Vec3& p) const {
  const octomap::OcTreeNode* n = impl_->tree.search(p[0], p[1], p[2]);
  if (!n) return CellState::Unknown;
  return impl_->tree.isNodeOccupied(n) ? CellState::Occupied : CellState::Free;
}

void OctoMapper::known(const double* pts, size_t n, uint8_t* out) const {
  for (size_t i = 0; i < n; ++i)
    out[i] = known({pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]}) ? 1 : 0;
}

void OctoMapper::cell_state(const double* pts, size_t n, uint8_t* out) const {
  for (size_t i = 0; i < n; ++i) {
    const CellState c = state_at({pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]});
    out[i] = c == CellState::Occupied ? CAVERN_CELL_OCCUPIED
             : c == CellState::Free   ? CAVERN_CELL_FREE
                                      : CAVERN_CELL_UNKNOWN;
  }
}

void OctoMapper::set_cell(const GridKey& k, CellState s) {
  if (s == CellState::Unknown) throw std::invalid_argument("set_cell: cannot set unknown");
  auto& tree = impl_->tree;
  impl_->saturated.erase(to_okey(k));
  tree.setNodeValue(to_okey(k), s == CellState::Occupied ? tree.getClampingThresMaxLog()
                                                         : tree.getClampingThresMinLog());
  impl_->collect_changes();
}

std::vector<std::pair<GridKey, CellState>> OctoMapper::known_cells() const {
  std::vector<std::pair<GridKey, CellState>> out;
  auto& tree = impl_->tree;
  const unsigned maxd = tree.getTreeDepth();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const CellState s = tree.isNodeOccupied(*it) ? CellState::Occupied : CellState::Free;
    const GridKey base = from_okey(it.getIndexKey());
    const int n = 1 << (maxd - it.getDepth());
    for (int dx = 0; dx < n; ++dx)
      for (int dy = 0; dy < n; ++dy)
        for (int dz = 0; dz < n; ++dz) out.push_back({{base.x + dx, base.y + dy, base.z + dz}, s});
  }
  return out;
}

void OctoMapper::save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  if (!impl_->tree.writeBinaryConst(tmp)) throw std::runtime_error("cannot write " + tmp);
  std::filesystem::rename(tmp, path);
}

void OctoMapper::load(const std::string& path) {
  auto& tree = impl_->tree;
  if (!tree.readBinary(path)) throw std::runtime_error(path + ": not an OctoMap .bt file");
  if (std::fabs(tree.getResolution() - p_.resolution_m) > 1e-9)
    throw std::runtime_error(path + ": resolution " + std::to_string(tree.getResolution()) +
                             " m, expected " + std::to_string(p_.resolution_m) + " m");
  impl_->saturated.clear();
  impl_->changed.clear();
  impl_->changed_occ.clear();
}

size_t OctoMapper::num_nodes() const { return impl_->tree.size(); }
size_t OctoMapper::memory_bytes() const { return impl_->tree.memoryUsage(); }

}  // namespace cavern::explore
