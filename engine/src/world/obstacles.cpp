#include "world/obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "world/lidar.hpp"

namespace cavern {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Cloud {
  const std::vector<double>* pts = nullptr;
  size_t kdtree_get_point_count() const { return pts->size() / 3; }
  double kdtree_get_pt(size_t i, size_t d) const { return (*pts)[3 * i + d]; }
  template <class BBOX>
  bool kdtree_get_bbox(BBOX&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud,
                                                 3, uint32_t>;
}  // namespace

struct Obstacles::Index {
  Cloud cloud;
  Tree tree;
  explicit Index(const std::vector<double>& pts)
      : cloud{&pts}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree.buildIndex();
  }
};

namespace {
double c_nearest(void* ctx, const double* p, size_t* index) {
  return static_cast<const Obstacles*>(ctx)->nearest(Eigen::Vector3d(p[0], p[1], p[2]), index);
}
double c_box(void* ctx, const double* lo, const double* hi) {
  return static_cast<const Obstacles*>(ctx)->box_distance(Eigen::Vector3d(lo[0], lo[1], lo[2]),
                                                          Eigen::Vector3d(hi[0], hi[1], hi[2]));
}
size_t c_within(void* ctx, const double* p, double r, size_t* out, size_t max_out) {
  return static_cast<const Obstacles*>(ctx)->within(Eigen::Vector3d(p[0], p[1], p[2]), r, out,
                                                    max_out);
}
size_t c_knn(void* ctx, const double* p, size_t k, size_t* out) {
  return static_cast<const Obstacles*>(ctx)->k_nearest(Eigen::Vector3d(p[0], p[1], p[2]), k, out);
}
}  // namespace

Obstacles::Obstacles() {
  abi_.ctx = this;
  abi_.nearest = &c_nearest;
  abi_.box_distance = &c_box;
  abi_.within = &c_within;
  abi_.k_nearest = &c_knn;
  rebuild();
}

Obstacles::~Obstacles() = default;

void Obstacles::rebuild() {
  index_.reset();
  if (!points_.empty()) index_ = std::make_unique<Index>(points_);
  abi_.count = size();
  abi_.points = points_.data();
}

void Obstacles::update(const Scan& scan, int keep_scans) {
  history_.push_back(scan.points_world);
  while (history_.size() > size_t(std::max(1, keep_scans))) history_.pop_front();
  if (history_.size() == 1) {
    points_ = history_.front();
  } else {
    points_.clear();
    for (const auto& h : history_) points_.insert(points_.end(), h.begin(), h.end());
  }
  rebuild();
}

void Obstacles::set_points(std::vector<double> points) {
  history_.clear();
  points.resize(points.size() / 3 * 3);
  points_ = std::move(points);
  rebuild();
}

void Obstacles::clear() { set_points({}); }

double Obstacles::nearest(const Eigen::Vector3d& p, size_t* idx) const {
  if (!index_) {
    if (idx) *idx = 0;
    return kInf;
  }
  uint32_t i = 0;
  double d2 = 0;
  nanoflann::KNNResultSet<double, uint32_t> rs(1);
  rs.init(&i, &d2);
  index_->tree.findNeighbors(rs, p.data(), nanoflann::SearchParams());
  if (idx) *idx = i;
  return std::sqrt(d2);
}

size_t Obstacles::k_nearest(const Eigen::Vector3d& p, size_t k, size_t* out) const {
  if (!index_ || k == 0) return 0;
  k = std::min(k, size());
  std::vector<uint32_t> ids(k);
  std::vector<double> d2(k);
  const size_t n = index_->tree.knnSearch(p.data(), k, ids.data(), d2.data());
  for (size_t i = 0; i < n; ++i) out[i] = ids[i];
  return n;
}

size_t Obstacles::within(const Eigen::Vector3d& p, double r, size_t* out, size_t max_out) const {
  if (!index_ || !(r >= 0)) return 0;
  std::vector<std::pair<uint32_t, double>> found;
  nanoflann::SearchParams sp;
  sp.sorted = true;
  const size_t n = index_->tree.radiusSearch(p.data(), r * r, found, sp);
  for (size_t i = 0; i < n && i < max_out; ++i) out[i] = found[i].first;
  return n;
}

std::vector<size_t> Obstacles::within(const Eigen::Vector3d& p, double r) const {
  std::vector<size_t> out(size());
  out.resize(within(p, r, out.data(), out.size()));
  return out;
}

// Depth-first over nanoflann's nodes, nearer cell first, pruning cells whose box-to-box
// distance is not below the best point found. Cells: child1 holds points with
// x[divfeat] <= divlow, child2 those with x[divfeat] >= divhigh (nanoflann's invariant).
double Obstacles::box_distance(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
  if (!index_) return kInf;
  const Tree& tree = index_->tree;
  using Node = Tree::Node;
  struct Cell {
    double lo[3], hi[3];
  };
  auto gap2 = [&](const Cell& c) {
    double s = 0;
    for (int a = 0; a < 3; ++a) {
      const double g = std::max({0.0, lo[a] - c.hi[a], c.lo[a] - hi[a]});
      s += g * g;
    }
    return s;
  };
  double best = kInf;
  const double* P = points_.data();
  struct Item {
    const Node* node;
    Cell cell;
    double d2;
  };
  std::vector<Item> stack;
  stack.reserve(64);
  Cell root;
  for (int a = 0; a < 3; ++a)
    root.lo[a] = tree.root_bbox[a].low, root.hi[a] = tree.root_bbox[a].high;
  stack.push_back({tree.root_node, root, gap2(root)});
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    if (it.d2 >= best) continue;
    const Node* n = it.node;
    if (!n->child1 && !n->child2) {
      for (auto i = n->node_type.lr.left; i < n->node_type.lr.right; ++i) {
        const double* q = P + 3 * size_t(tree.vAcc[i]);
        double s = 0;
        for (int a = 0; a < 3; ++a) {
          const double g = std::max({0.0, lo[a] - q[a], q[a] - hi[a]});
          s += g * g;
        }
        if (s < best) best = s;
      }
      if (best == 0) break;
      continue;
    }
    const int f = n->node_type.sub.divfeat;
    Item a{n->child1, it.cell, 0}, b{n->child2, it.cell, 0};
    a.cell.hi[f] = std::min(a.cell.hi[f], double(n->node_type.sub.divlow));
    b.cell.lo[f] = std::max(b.cell.lo[f], double(n->node_type.sub.divhigh));
    a.d2 = gap2(a.cell);
    b.d2 = gap2(b.cell);
    // Push the farther first so the nearer is popped first.
    if (a.d2 <= b.d2) {
      if (b.d2 < best) stack.push_back(b);
      if (a.d2 < best) stack.push_back(a);
    } else {
      if (a.d2 < best) stack.push_back(a);
      if (b.d2 < best) stack.push_back(b);
    }
  }
  return std::sqrt(best);
}

}  // namespace cavern
