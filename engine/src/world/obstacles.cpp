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
using KD = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud,
                                               3, uint32_t>;
}  // namespace

struct Obstacles::Tree {
  std::vector<double> pts;
  Cloud cloud;
  KD kd;
  explicit Tree(std::vector<double> p)
      : pts(std::move(p)),
        cloud{&pts},
        kd(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    kd.buildIndex();
  }
  size_t size() const { return pts.size() / 3; }
};

namespace {
// Where a tree's points sit in the window: tree point i is window point i + shift; points
// i < skip are not in the window.
struct Window {
  uint32_t skip = 0;
  int64_t shift = 0;
  size_t index(uint32_t i) const { return size_t(int64_t(i) + shift); }
};
}  // namespace

struct Obstacles::Part {
  const Tree* tree = nullptr;
  Window window;
};

namespace {

// nanoflann result sets (the interface its searchLevel uses: worstDist, addPoint, full) that
// skip a tree's leading points and translate indices into the window (Obstacles::search
// sets the Window base for each tree).
struct NearestSet : Window {
  double best = kInf;  // squared
  size_t idx = 0;
  bool full() const { return true; }
  double worstDist() const { return best; }
  bool addPoint(double d2, uint32_t i) {
    // Strict: among equal distances the first found wins (as nanoflann's KNNResultSet(1)).
    if (i >= skip && d2 < best) best = d2, idx = index(i);
    return true;
  }
};

struct KnnSet : Window {
  size_t k = 0, count = 0;
  std::vector<std::pair<double, size_t>> items;  // (d2, window index), nearest first
  explicit KnnSet(size_t cap) : k(cap), items(cap) {}
  bool full() const { return count == k; }
  double worstDist() const { return count < k ? kInf : items[k - 1].first; }
  bool addPoint(double d2, uint32_t i) {
    if (i < skip) return true;
    size_t j = count;
    // Insert after equal distances, as nanoflann's KNNResultSet.
    for (; j > 0 && items[j - 1].first > d2; --j)
      if (j < k) items[j] = items[j - 1];
    if (j < k) {
      items[j] = {d2, index(i)};
      if (count < k) ++count;
    }
    return true;
  }
};

struct RadiusSet : Window {
  double r2 = 0;
  std::vector<std::pair<double, size_t>> items;
  bool full() const { return true; }
  double worstDist() const { return r2; }
  bool addPoint(double d2, uint32_t i) {
    if (i >= skip && d2 < r2) items.push_back({d2, index(i)});
    return true;
  }
};

// Exact distance from the box [lo, hi] to the tree's points i >= skip, given that some point
// is already known at squared distance best2: depth-first over nanoflann's nodes, nearer cell
// first, pruning cells whose box-to-box distance is not below the best. Cells: child1 holds
// points with x[divfeat] <= divlow, child2 those with x[divfeat] >= divhigh (nanoflann's
// invariant).
double box_distance2(const KD& tree, const double* P, uint32_t skip, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi, double best) {
  using Node = KD::Node;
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
        const uint32_t id = tree.vAcc[i];
        if (id < skip) continue;
        const double* q = P + 3 * size_t(id);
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
  return best;
}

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
  publish();
}

Obstacles::~Obstacles() = default;

int Obstacles::group_for(int keep_scans) {
  if (keep_scans <= 2) return 1;
  return std::max(1, int(std::lround(std::sqrt(2.0 * keep_scans))));
}

void Obstacles::publish() {
  abi_.count = size();
  abi_.points = points_.data();
}

size_t Obstacles::parts(Part* out) const {
  size_t n = 0;
  // The small tree first: it holds the newest scans, taken nearest the vehicle, so its best
  // usually bounds the search of the big one tightly.
  const size_t live_big = big_ ? big_->size() - big_skip_ : 0;
  if (small_) out[n++] = {small_.get(), {0, int64_t(live_big)}};
  if (live_big > 0) out[n++] = {big_.get(), {uint32_t(big_skip_), -int64_t(big_skip_)}};
  return n;
}

template <class Set>
void Obstacles::search(Set& rs, const Eigen::Vector3d& p) const {
  Part ps[2];
  const size_t np = parts(ps);
  for (size_t j = 0; j < np; ++j) {
    static_cast<Window&>(rs) = ps[j].window;
    ps[j].tree->kd.findNeighbors(rs, p.data(), nanoflann::SearchParams());
  }
}

void Obstacles::update(const Scan& scan, int keep_scans, bool windowed) {
  const size_t keep = size_t(std::max(1, keep_scans));
  history_.push_back(scan.points_world);
  history_id_.push_back(next_id_++);
  while (history_.size() > keep) history_.pop_front(), history_id_.pop_front();
  const uint64_t first = history_id_.front(), newest = history_id_.back();

  points_.clear();
  for (const auto& h : history_) points_.insert(points_.end(), h.begin(), h.end());

  const uint64_t group = windowed ? uint64_t(group_for(keep_scans)) : 1;
  const bool rebuild_big = !big_from_history_ || first > big_last_ || newest - big_last_ >= group;
  if (rebuild_big) {
    small_.reset();
    big_.reset();
    if (!points_.empty()) big_ = std::make_unique<Tree>(points_);
    points_indexed_ += size();
    big_from_history_ = true;
    big_first_ = first;
    big_last_ = newest;
    big_scan_points_.clear();
    for (const auto& h : history_) big_scan_points_.push_back(h.size() / 3);
    big_skip_ = 0;
  } else {
    // The big tree's scans before `first` have left the window.
    big_skip_ = 0;
    for (uint64_t id = big_first_; id < first; ++id) big_skip_ += big_scan_points_[id - big_first_];
    std::vector<double> recent;
    for (size_t j = 0; j < history_.size(); ++j)
      if (history_id_[j] > big_last_)
        recent.insert(recent.end(), history_[j].begin(), history_[j].end());
    small_.reset();
    if (!recent.empty()) small_ = std::make_unique<Tree>(std::move(recent));
    if (small_) points_indexed_ += small_->size();
  }
  publish();
}

void Obstacles::set_points(std::vector<double> points) {
  history_.clear();
  history_id_.clear();
  points.resize(points.size() / 3 * 3);
  points_ = std::move(points);
  small_.reset();
  big_.reset();
  if (!points_.empty()) big_ = std::make_unique<Tree>(points_);
  points_indexed_ += size();
  big_from_history_ = false;
  big_scan_points_.clear();
  big_skip_ = 0;
  publish();
}

void Obstacles::clear() { set_points({}); }

double Obstacles::nearest(const Eigen::Vector3d& p, size_t* idx) const {
  NearestSet rs;
  search(rs, p);
  if (idx) *idx = rs.idx;
  return std::sqrt(rs.best);
}

size_t Obstacles::k_nearest(const Eigen::Vector3d& p, size_t k, size_t* out) const {
  k = std::min(k, size());
  if (k == 0) return 0;
  KnnSet rs(k);
  search(rs, p);
  for (size_t i = 0; i < rs.count; ++i) out[i] = rs.items[i].second;
  return rs.count;
}

size_t Obstacles::within(const Eigen::Vector3d& p, double r, size_t* out, size_t max_out) const {
  if (!(r >= 0)) return 0;
  RadiusSet rs;
  rs.r2 = r * r;
  search(rs, p);
  std::sort(rs.items.begin(), rs.items.end());  // nearest first, ties by index
  const size_t n = rs.items.size();
  for (size_t i = 0; i < n && i < max_out; ++i) out[i] = rs.items[i].second;
  return n;
}

std::vector<size_t> Obstacles::within(const Eigen::Vector3d& p, double r) const {
  std::vector<size_t> out(size());
  out.resize(within(p, r, out.data(), out.size()));
  return out;
}

double Obstacles::box_distance(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
  Part ps[2];
  const size_t np = parts(ps);
  double best = kInf;
  for (size_t j = 0; j < np && best > 0; ++j)
    best = box_distance2(ps[j].tree->kd, ps[j].tree->pts.data(), ps[j].window.skip, lo, hi, best);
  return std::sqrt(best);
}

}  // namespace cavern
