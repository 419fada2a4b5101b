// Seeded random streams. Each source of randomness (disturbance, estimate noise, LIDAR ...)
// owns a stream derived from the scenario seed and the source's name, so enabling one source
// never changes another's sequence. The generator and the normal sampler are written here
// (not std::normal_distribution) so that sequences are the same with every standard library.
#ifndef CAVERN_CORE_RANDOM_HPP
#define CAVERN_CORE_RANDOM_HPP

#include <cmath>
#include <cstdint>
#include <string_view>

namespace cavern {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// FNV-1a of a name, to derive per-source seeds.
inline uint64_t hash_name(std::string_view s) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (char c : s) h = (h ^ static_cast<uint8_t>(c)) * 0x100000001b3ull;
  return h;
}

inline uint64_t stream_seed(uint64_t seed, std::string_view source) {
  return splitmix64(splitmix64(seed) ^ hash_name(source));
}

// xoshiro256** (Blackman and Vigna): small, fast, good statistical quality.
class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t z = seed;
    for (auto& w : s_) w = z = splitmix64(z);
  }
  uint64_t next() {
    const uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal (Box-Muller; one of the pair is kept for the next call).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = 0;
    while (u1 <= 0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2 * M_PI * u2);
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

// A first-order (Ornstein-Uhlenbeck-like) process kept inside [-bound, bound] by reflection:
// stationary standard deviation bound/2 before reflection, time constant tau.
class BoundedProcess {
 public:
  BoundedProcess() = default;
  BoundedProcess(double bound, double tau, double dt)
      : bound_(bound), a_(std::exp(-dt / tau)), b_(std::sqrt(1 - a_ * a_) * bound / 2) {}
  double step(Rng& rng) {
    if (bound_ <= 0) return 0;
    double v = a_ * value_ + b_ * rng.normal();
    // Reflect at the bounds (twice at most for any realistic step), then clamp exactly.
    if (v > bound_) v = 2 * bound_ - v;
    if (v < -bound_) v = -2 * bound_ - v;
    value_ = std::fmin(bound_, std::fmax(-bound_, v));
    return value_;
  }
  double value() const { return value_; }

 private:
  double bound_ = 0, a_ = 0, b_ = 0, value_ = 0;
};

}  // namespace cavern

#endif  // CAVERN_CORE_RANDOM_HPP
