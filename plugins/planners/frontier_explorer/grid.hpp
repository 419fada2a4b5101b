// Grid keys and the occupancy query interface the exploration algorithms run on.
//
// A GridKey indexes a cell of the finest level of the map: cell (i, j, k) covers
// [i*res, (i+1)*res) x ... and its centre is ((i + 0.5) * res, ...). This is OctoMap's key
// minus its 2^15 offset, so the same cells are meant on both sides (OctoMapper converts).
// The algorithms (Frontiers, AStar) only see OccupancyQuery, so tests can run them on a
// hand-built grid or on a real OctoMap.
#ifndef CAVERN_PLUGINS_FRONTIER_EXPLORER_GRID_HPP
#define CAVERN_PLUGINS_FRONTIER_EXPLORER_GRID_HPP

#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace cavern::explore {

using Vec3 = std::array<double, 3>;

inline Vec3 operator+(const Vec3& a, const Vec3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Vec3 operator-(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec3 operator*(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double dist(const Vec3& a, const Vec3& b) { return norm(a - b); }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

struct GridKey {
  int32_t x = 0, y = 0, z = 0;
  bool operator==(const GridKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator!=(const GridKey& o) const { return !(*this == o); }
  GridKey operator+(const GridKey& o) const { return {x + o.x, y + o.y, z + o.z}; }
};

// Packs a key into 64 bits (21 bits per axis, offset so that negative indices fit).
inline uint64_t pack(const GridKey& k) {
  constexpr int64_t off = 1 << 20;
  return (static_cast<uint64_t>(k.x + off) << 42) | (static_cast<uint64_t>(k.y + off) << 21) |
         static_cast<uint64_t>(k.z + off);
}
inline GridKey unpack(uint64_t p) {
  constexpr int64_t off = 1 << 20;
  constexpr uint64_t m = (1u << 21) - 1;
  return {static_cast<int32_t>(static_cast<int64_t>((p >> 42) & m) - off),
          static_cast<int32_t>(static_cast<int64_t>((p >> 21) & m) - off),
          static_cast<int32_t>(static_cast<int64_t>(p & m) - off)};
}

struct KeyHash {
  size_t operator()(const GridKey& k) const {
    uint64_t h = pack(k) * 0x9E3779B97F4A7C15ull;
    return static_cast<size_t>(h ^ (h >> 29));
  }
};
struct PackedHash {
  size_t operator()(uint64_t p) const {
    uint64_t h = p * 0x9E3779B97F4A7C15ull;
    return static_cast<size_t>(h ^ (h >> 29));
  }
};

enum class CellState : uint8_t { Unknown = 0, Free = 1, Occupied = 2 };

// Read access to an occupancy map at its finest resolution.
class OccupancyQuery {
 public:
  virtual ~OccupancyQuery() = default;
  virtual CellState state(const GridKey& k) const = 0;
  virtual double resolution() const = 0;

  GridKey key(const Vec3& p) const {
    const double r = resolution();
    return {static_cast<int32_t>(std::floor(p[0] / r)), static_cast<int32_t>(std::floor(p[1] / r)),
            static_cast<int32_t>(std::floor(p[2] / r))};
  }
  Vec3 center(const GridKey& k) const {
    const double r = resolution();
    return {(k.x + 0.5) * r, (k.y + 0.5) * r, (k.z + 0.5) * r};
  }
};

// A plain hash-map grid (tests, hand-built mazes). Cells not set are unknown.
class HashGrid : public OccupancyQuery {
 public:
  explicit HashGrid(double res) : res_(res) {}
  CellState state(const GridKey& k) const override {
    auto it = cells_.find(pack(k));
    return it == cells_.end() ? CellState::Unknown : it->second;
  }
  double resolution() const override { return res_; }
  void set(const GridKey& k, CellState s) {
    if (s == CellState::Unknown)
      cells_.erase(pack(k));
    else
      cells_[pack(k)] = s;
  }
  size_t size() const { return cells_.size(); }

 private:
  double res_;
  std::unordered_map<uint64_t, CellState, PackedHash> cells_;
};

// The 6 face neighbours (the 4 horizontal ones first) and the 26 neighbours of a cell.
inline const std::array<GridKey, 6>& face_neighbours() {
  static const std::array<GridKey, 6> n{
      {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}};
  return n;
}
inline const std::vector<GridKey>& all_neighbours() {
  static const std::vector<GridKey> n = [] {
    std::vector<GridKey> v;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (dx || dy || dz) v.push_back({dx, dy, dz});
    return v;
  }();
  return n;
}

}  // namespace cavern::explore

#endif
