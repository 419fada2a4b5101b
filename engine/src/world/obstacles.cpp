#include "world/obstacles.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <unordered_set>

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
  // Leaves of 20 points build 12% faster than nanoflann's usual 10 (bench_world --obstacles),
  // which matters for the forest's scan trees; one tree over the window is queried far more
  // often than rebuilt, and its queries are faster with leaves of 10.
  static constexpr size_t kScanLeaf = 20, kWholeLeaf = 10;
  Tree(std::vector<double> p, size_t leaf)
      : pts(std::move(p)),
        cloud{&pts},
        kd(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(leaf)) {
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

// The C views: abi() searches the extra points (Extra), sensed_abi() does not.
template <bool Extra>
double c_nearest(void* ctx, const double* p, size_t* index) {
  return static_cast<const Obstacles*>(ctx)->nearest(Eigen::Vector3d(p[0], p[1], p[2]), index,
                                                     Extra);
}
template <bool Extra>
double c_box(void* ctx, const double* lo, const double* hi) {
  return static_cast<const Obstacles*>(ctx)->box_distance(
      Eigen::Vector3d(lo[0], lo[1], lo[2]), Eigen::Vector3d(hi[0], hi[1], hi[2]), Extra);
}
template <bool Extra>
size_t c_within(void* ctx, const double* p, double r, size_t* out, size_t max_out) {
  return static_cast<const Obstacles*>(ctx)->within(Eigen::Vector3d(p[0], p[1], p[2]), r, out,
                                                    max_out, Extra);
}
template <bool Extra>
size_t c_knn(void* ctx, const double* p, size_t k, size_t* out) {
  return static_cast<const Obstacles*>(ctx)->k_nearest(Eigen::Vector3d(p[0], p[1], p[2]), k, out,
                                                       Extra);
}
template <bool Extra>
void wire(cavern_obstacles& abi, void* ctx) {
  abi.ctx = ctx;
  abi.nearest = &c_nearest<Extra>;
  abi.box_distance = &c_box<Extra>;
  abi.within = &c_within<Extra>;
  abi.k_nearest = &c_knn<Extra>;
}
}  // namespace

struct Obstacles::Part {
  const Tree* tree = nullptr;
  Window window;
};

struct Obstacles::Node {
  std::unique_ptr<Tree> tree;       // null when the scans have no point
  uint64_t first = 0, last = 0;     // sequence numbers of its scans
  int level = 0;                    // base^level scans when built; -1: one tree over the window
  std::vector<size_t> scan_points;  // points per scan, oldest first
};

namespace {
// The point the calling thread's last nearest() query found, per cloud state: consecutive
// queries (a trajectory's steps) are near one another, so its distance to the new query
// point bounds the answer tightly from the start and every tree is searched with it. The
// bound is an actual point's distance, computed as nanoflann's L2_Simple_Adaptor does, so
// the answer is the same as without it. States are numbered across all objects.
std::atomic<uint64_t> g_states{0};
struct LastNearest {
  uint64_t state = 0;
  size_t idx = 0;
};
thread_local LastNearest t_last;
}  // namespace

Obstacles::Obstacles() : Obstacles(Shape{}) {}

Obstacles::Obstacles(Shape shape) : shape_(shape) {
  shape_.base = std::max(2, shape_.base);
  shape_.max_tree_scans = std::max(1, shape_.max_tree_scans);
  wire<true>(abi_, this);
  wire<false>(sensed_abi_, this);
  publish();
}

Obstacles::~Obstacles() = default;

size_t Obstacles::trees() const { return parts_.size(); }

void Obstacles::publish() {
  state_ = ++g_states;
  abi_.count = size();
  abi_.points = data();
  sensed_abi_.count = sensed_size();
  sensed_abi_.points = data();
}

namespace {
// The squared distance from the box [lo, hi] (a point when lo = hi) to a tree's bounding
// box: no point of the tree is nearer.
double bbox_gap2(const KD& kd, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  double s = 0;
  for (int a = 0; a < 3; ++a) {
    const double g = std::max({0.0, kd.root_bbox[a].low - hi[a], lo[a] - kd.root_bbox[a].high});
    s += g * g;
  }
  return s;
}
}  // namespace

template <class Set>
void Obstacles::search(Set& rs, const Eigen::Vector3d& p, bool extra) const {
  const Part extra_part{extra_tree_.get(), {0, int64_t(sensed_size())}};
  const size_t n = parts_.size() + (extra && extra_tree_ ? 1 : 0);
  for (size_t j = 0; j < n; ++j) {
    const Part& part = j < parts_.size() ? parts_[j] : extra_part;
    // Skipping a tree no nearer than the current worst keeps every result set's answer: each
    // accepts only points strictly nearer than worstDist().
    if (bbox_gap2(part.tree->kd, p, p) >= rs.worstDist()) continue;
    static_cast<Window&>(rs) = part.window;
    part.tree->kd.findNeighbors(rs, p.data(), nanoflann::SearchParams());
  }
}

void Obstacles::drop_extra() {
  buf_.resize(buf_.size() - 3 * extra_count_);
  extra_count_ = 0;
  extra_tree_.reset();
}

void Obstacles::set_extra(std::vector<double> points) {
  drop_extra();
  points.resize(points.size() / 3 * 3);
  buf_.insert(buf_.end(), points.begin(), points.end());
  extra_count_ = points.size() / 3;
  if (extra_count_ > 0) {
    extra_tree_ = std::make_unique<Tree>(std::move(points), Tree::kScanLeaf);
    points_indexed_ += extra_count_;
  }
  publish();
}

void Obstacles::find_parts() {
  parts_.clear();
  const uint64_t first = scan_id_.empty() ? 0 : scan_id_.front();
  size_t offset = 0;
  for (const Node& n : forest_) {
    size_t skip = 0;
    for (uint64_t id = n.first; id < first && id <= n.last; ++id)
      skip += n.scan_points[id - n.first];
    const size_t live = n.tree ? n.tree->size() - skip : 0;
    if (live > 0)
      parts_.push_back({n.tree.get(), {uint32_t(skip), int64_t(offset) - int64_t(skip)}});
    offset += live;
  }
  // Newest first: the newest scans were taken nearest the vehicle, so their best usually
  // bounds the search of the older trees tightly.
  std::reverse(parts_.begin(), parts_.end());
  // The near memory (windowed: one tree of its own; otherwise in the whole tree) is oldest.
  if (near_tree_) parts_.push_back({near_tree_.get(), {0, int64_t(offset)}});
}

void Obstacles::add_scan_tree(size_t scan) {
  size_t begin = 0;
  for (size_t j = 0; j < scan; ++j) begin += scan_points_[j];
  const size_t n = scan_points_[scan];
  Node node;
  node.first = node.last = scan_id_[scan];
  node.scan_points = {n};
  if (n > 0) {
    const double* p = data() + 3 * begin;
    node.tree = std::make_unique<Tree>(std::vector<double>(p, p + 3 * n), Tree::kScanLeaf);
    points_indexed_ += n;
  }
  forest_.push_back(std::move(node));
  // Merge the newest `base` trees while they are of one level and the merged tree is allowed.
  const size_t b = size_t(shape_.base);
  const uint64_t first = scan_id_.front();
  for (;;) {
    if (forest_.size() < b) return;
    const int level = forest_.back().level;
    size_t scans = 1;
    for (int l = 0; l <= level; ++l) scans *= b;
    if (scans > size_t(shape_.max_tree_scans)) return;
    const size_t from = forest_.size() - b;
    for (size_t j = from; j < forest_.size(); ++j)
      if (forest_[j].level != level) return;
    Node merged;
    merged.level = level + 1;
    merged.last = forest_.back().last;
    std::vector<double> pts;
    for (size_t j = from; j < forest_.size(); ++j) {
      const Node& m = forest_[j];
      size_t skip = 0;
      for (uint64_t id = m.first; id <= m.last; ++id) {
        const size_t k = m.scan_points[id - m.first];
        if (id < first) {
          skip += k;  // left the window: not merged
        } else {
          if (merged.scan_points.empty()) merged.first = id;
          merged.scan_points.push_back(k);
        }
      }
      if (m.tree) pts.insert(pts.end(), m.tree->pts.begin() + long(3 * skip), m.tree->pts.end());
    }
    forest_.resize(from);
    if (merged.scan_points.empty()) continue;  // cannot happen: the newest scan is in the window
    if (!pts.empty()) {
      points_indexed_ += pts.size() / 3;
      merged.tree = std::make_unique<Tree>(std::move(pts), Tree::kScanLeaf);
    }
    forest_.push_back(std::move(merged));
  }
}

void Obstacles::index_whole_window(uint64_t first, uint64_t last, std::vector<size_t> scan_points) {
  forest_.clear();
  Node whole;
  whole.level = -1;
  whole.first = first;
  whole.last = last;
  whole.scan_points = std::move(scan_points);
  if (!empty()) whole.tree = std::make_unique<Tree>(points(), Tree::kWholeLeaf);
  points_indexed_ += size();
  forest_.push_back(std::move(whole));
}

void Obstacles::set_near_memory(double radius_m, double voxel_m) {
  near_radius_ = radius_m > 0 ? radius_m : 0;
  near_voxel_ = voxel_m > 0 ? voxel_m : 0.05;
}

namespace {
// The points of cand within radius of origin, one per voxel (the first), in their order.
std::vector<double> thin_near(const std::vector<double>& cand, const Eigen::Vector3d& origin,
                              double radius, double voxel) {
  struct KeyHash {
    size_t operator()(const std::array<int64_t, 3>& k) const {
      uint64_t h = 1469598103934665603ull;
      for (int64_t v : k) h = (h ^ uint64_t(v)) * 1099511628211ull;
      return size_t(h);
    }
  };
  std::unordered_set<std::array<int64_t, 3>, KeyHash> seen;
  std::vector<double> out;
  const double r2 = radius * radius;
  for (size_t i = 0; i + 2 < cand.size(); i += 3) {
    const Eigen::Vector3d c(cand[i], cand[i + 1], cand[i + 2]);
    if ((c - origin).squaredNorm() > r2) continue;
    const std::array<int64_t, 3> key = {int64_t(std::floor(c.x() / voxel)),
                                        int64_t(std::floor(c.y() / voxel)),
                                        int64_t(std::floor(c.z() / voxel))};
    if (seen.insert(key).second) out.insert(out.end(), {c.x(), c.y(), c.z()});
  }
  return out;
}
}  // namespace

void Obstacles::update(const Scan& scan, int keep_scans, bool windowed) {
  const size_t keep = size_t(std::max(1, keep_scans));
  drop_extra();
  if (scan_id_.empty()) buf_.clear(), begin_ = 0, forest_.clear();  // after set_points()
  // The near memory leaves the end of the buffer while the window moves.
  std::vector<double> near(buf_.end() - long(3 * near_count_), buf_.end());
  buf_.resize(buf_.size() - 3 * near_count_);
  near_count_ = 0;
  near_tree_.reset();
  const size_t n = scan.points_world.size() / 3;
  buf_.insert(buf_.end(), scan.points_world.begin(), scan.points_world.begin() + long(3 * n));
  scan_points_.push_back(n);
  scan_id_.push_back(next_id_++);
  size_t expired = 0;
  while (scan_points_.size() > keep)
    expired += scan_points_.front(), scan_points_.pop_front(), scan_id_.pop_front();
  if (near_radius_ > 0) {
    near.insert(near.end(), buf_.begin() + long(begin_), buf_.begin() + long(begin_ + 3 * expired));
    // The newest sensor origin: the last return's, else the last miss's, else the last known.
    for (const std::vector<double>* o : {&scan.origins, &scan.miss_origins})
      if (o->size() >= 3) {
        near_origin_ = Eigen::Map<const Eigen::Vector3d>(o->data() + o->size() - 3);
        break;
      }
    near = thin_near(near, near_origin_, near_radius_, near_voxel_);
  } else {
    near.clear();
  }
  begin_ += 3 * expired;
  if (begin_ > buf_.size() - begin_)
    buf_.erase(buf_.begin(), buf_.begin() + long(begin_)), begin_ = 0;
  buf_.insert(buf_.end(), near.begin(), near.end());
  near_count_ = near.size() / 3;
  if (near_count_ > 0 && windowed) {
    near_tree_ = std::make_unique<Tree>(std::move(near), Tree::kScanLeaf);
    points_indexed_ += near_count_;
  }
  const uint64_t first = scan_id_.front(), newest = scan_id_.back();

  if (!windowed) {
    index_whole_window(first, newest,
                       std::vector<size_t>(scan_points_.begin(), scan_points_.end()));
  } else {
    while (!forest_.empty() && forest_.front().last < first) forest_.erase(forest_.begin());
    const bool follows = !forest_.empty() && forest_.back().level >= 0 &&
                         forest_.back().last + 1 == newest && forest_.front().first <= first;
    if (follows || scan_id_.size() == 1) {
      if (!follows) forest_.clear();
      add_scan_tree(scan_id_.size() - 1);
    } else {  // the window was indexed otherwise (windowed = false before): rebuild it
      forest_.clear();
      for (size_t j = 0; j < scan_id_.size(); ++j) add_scan_tree(j);
    }
  }
  find_parts();
  publish();
}

void Obstacles::set_points(std::vector<double> points) {
  drop_extra();
  near_count_ = 0;
  near_tree_.reset();
  scan_points_.clear();
  scan_id_.clear();
  points.resize(points.size() / 3 * 3);
  buf_ = std::move(points);
  begin_ = 0;
  index_whole_window(0, 0, {size()});
  find_parts();
  publish();
}

void Obstacles::clear() { set_points({}); }

double Obstacles::nearest(const Eigen::Vector3d& p, size_t* idx, bool extra) const {
  NearestSet rs;
  if (t_last.state == state_ && t_last.idx < (extra ? size() : sensed_size())) {
    const double* q = data() + 3 * t_last.idx;
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double diff = p[a] - q[a];
      d2 += diff * diff;
    }
    rs.best = d2;
    rs.idx = t_last.idx;
  }
  search(rs, p, extra);
  if (std::isfinite(rs.best)) t_last = {state_, rs.idx};
  if (idx) *idx = rs.idx;
  return std::sqrt(rs.best);
}

size_t Obstacles::k_nearest(const Eigen::Vector3d& p, size_t k, size_t* out, bool extra) const {
  k = std::min(k, extra ? size() : sensed_size());
  if (k == 0) return 0;
  KnnSet rs(k);
  search(rs, p, extra);
  for (size_t i = 0; i < rs.count; ++i) out[i] = rs.items[i].second;
  return rs.count;
}

size_t Obstacles::within(const Eigen::Vector3d& p, double r, size_t* out, size_t max_out,
                         bool extra) const {
  if (!(r >= 0)) return 0;
  RadiusSet rs;
  rs.r2 = r * r;
  search(rs, p, extra);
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

double Obstacles::box_distance(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                               bool extra) const {
  return std::sqrt(box_distance2_below(lo, hi, kInf, extra));
}

bool Obstacles::any_in_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, bool extra) const {
  // Below the least positive double only 0 is left: every cell apart from the box is pruned.
  return box_distance2_below(lo, hi, std::numeric_limits<double>::min(), extra) == 0;
}

double Obstacles::box_distance2_below(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                      double best, bool extra) const {
  const size_t n = parts_.size() + (extra && extra_tree_ ? 1 : 0);
  for (size_t j = 0; j < n && best > 0; ++j) {
    const Tree& t = j < parts_.size() ? *parts_[j].tree : *extra_tree_;
    const uint32_t skip = j < parts_.size() ? parts_[j].window.skip : 0;
    if (bbox_gap2(t.kd, lo, hi) >= best) continue;
    best = box_distance2(t.kd, t.pts.data(), skip, lo, hi, best);
  }
  return best;
}

}  // namespace cavern
