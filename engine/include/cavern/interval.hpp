// The rigorous interval type that every cavern plugin and the engine agree on.
//
// Boost.Interval with Boost's "opposite" arithmetic policy (rounded_arith_opp: the FPU
// rounds upward and lower bounds are computed as -((-a) - b)), plus transcendental
// functions whose libm results are widened outward by one ulp (glibc documents <= 1 ulp
// for sin/cos on x86-64 and its sin/cos ignore the rounding mode). FACTS.md measured that
// the paper's save_state<rounded_transc_exact<double>> does no outward rounding at all and
// that rounded_arith_std is miscompiled by g++ 12; this type avoids both.
//
// Two flavours:
//  - cavern::Interval: every operation saves, sets and restores the rounding mode (slow,
//    safe anywhere);
//  - cavern::IntervalRaw: no rounding-mode changes; only correct while a
//    cavern::RoundingGuard is alive. Hold one guard per flow (e.g. around a whole RK4
//    integration), never per operation: this is ~6x faster.
// Inside a guard the FPU rounds upward: plain double code there rounds upward too.
//
// Sources that use these types must be compiled with -frounding-math and never with
// -ffast-math (cavern's CMake helper cavern_interval_sources() does that).
#ifndef CAVERN_INTERVAL_HPP
#define CAVERN_INTERVAL_HPP

#include <algorithm>
#include <bit>
#include <boost/numeric/interval.hpp>
#include <cfenv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "cavern/plugin_abi.h"

namespace cavern {
namespace detail {

// Transcendental bounds: libm result widened outward by `Ulps` units in the last place.
template <class T, int Ulps = 1>
struct WidenedTransc : boost::numeric::interval_lib::rounded_arith_opp<T> {
  static T down(T v) {
    for (int i = 0; i < Ulps; ++i) v = next_down(v);
    return v;
  }
  static T up(T v) {
    for (int i = 0; i < Ulps; ++i) v = -next_down(-v);
    return v;
  }
  // std::nextafter(v, -inf), for double without the libm call (same result for every v).
  static T next_down(T v) {
    if constexpr (std::is_same_v<T, double> && std::numeric_limits<double>::is_iec559) {
      if (!(v > -std::numeric_limits<double>::infinity())) return v;  // NaN, -inf
      if (v == 0) return -std::numeric_limits<double>::denorm_min();
      const auto b = std::bit_cast<std::uint64_t>(v);
      return std::bit_cast<double>(v > 0 ? b - 1 : b + 1);  // +inf -> DBL_MAX
    } else {
      return std::nextafter(v, -std::numeric_limits<T>::infinity());
    }
  }
  T cos_down(const T& x) { return std::max(T(-1), down(std::cos(x))); }
  T cos_up(const T& x) { return std::min(T(1), up(std::cos(x))); }
  T sin_down(const T& x) { return std::max(T(-1), down(std::sin(x))); }
  T sin_up(const T& x) { return std::min(T(1), up(std::sin(x))); }
  // glibc's exp/log/atan/tan are not documented at 1 ulp in every mode: widen by two.
  T exp_down(const T& x) { return std::max(T(0), down(down(std::exp(x)))); }
  T exp_up(const T& x) { return up(up(std::exp(x))); }
  T log_down(const T& x) { return down(down(std::log(x))); }
  T log_up(const T& x) { return up(up(std::log(x))); }
  T tan_down(const T& x) { return down(down(std::tan(x))); }
  T tan_up(const T& x) { return up(up(std::tan(x))); }
  T atan_down(const T& x) { return down(down(std::atan(x))); }
  T atan_up(const T& x) { return up(up(std::atan(x))); }
};

// Round-to-nearest for the lifetime of the object, for calls into libm only (cavern::sin_cos);
// restores the previous mode after. On x86-64 with SSE math only MXCSR is switched (two
// ldmxcsr, ~11 ns the pair here, against ~26 ns for fesetround's pair, which also rewrites the
// x87 control word): double arithmetic and glibc's sin/cos/sincos use SSE only, and glibc's
// switch to round-to-nearest inside them reads MXCSR alone (SET_RESTORE_ROUND_53BIT is the
// SSE variant on x86-64), so the libm results are the same bits as under fesetround
// (tests/interval checks sincos on random arguments in both windows). The x87 control word
// keeps the caller's mode. Volatile asm with a memory clobber: the libm calls, which write
// their results to memory, are not moved across the switches. Elsewhere fesetround.
class NearestWindow {
 public:
#if defined(__x86_64__) && defined(__SSE2_MATH__) && defined(__GNUC__)
  NearestWindow() {
    asm volatile("stmxcsr %0" : "=m"(saved_) : : "memory");
    const unsigned nearest = saved_ & ~0x6000u;  // RC bits 13-14 = 00: round to nearest
    asm volatile("ldmxcsr %0" : : "m"(nearest) : "memory");
  }
  ~NearestWindow() { asm volatile("ldmxcsr %0" : : "m"(saved_) : "memory"); }

 private:
  unsigned saved_ = 0;
#else
  NearestWindow() : saved_(std::fegetround()) { std::fesetround(FE_TONEAREST); }
  ~NearestWindow() { std::fesetround(saved_); }

 private:
  int saved_;
#endif
 public:
  NearestWindow(const NearestWindow&) = delete;
  NearestWindow& operator=(const NearestWindow&) = delete;
};

}  // namespace detail

namespace bi = boost::numeric::interval_lib;

using IntervalRounding = detail::WidenedTransc<double>;
using Interval = boost::numeric::interval<
    double, bi::policies<bi::save_state<IntervalRounding>, bi::checking_base<double>>>;
using IntervalRaw = bi::unprotect<Interval>::type;

// Sets the FPU to round upward for its lifetime and restores the previous mode after.
using RoundingGuard = Interval::traits_type::rounding;

// x*x with the tight square of an interval (x*x over [-1, 2] would give [-2, 4]).
inline double sq(double x) { return x * x; }
template <class T, class P>
boost::numeric::interval<T, P> sq(const boost::numeric::interval<T, P>& x) {
  return boost::numeric::square(x);
}

inline double lower(double x) { return x; }
inline double upper(double x) { return x; }
template <class T, class P>
T lower(const boost::numeric::interval<T, P>& x) {
  return x.lower();
}
template <class T, class P>
T upper(const boost::numeric::interval<T, P>& x) {
  return x.upper();
}

// [RD(sqrt 2), RU(sqrt 2)] as constants (tests/interval checks them exactly). Not
// sqrt(IntervalRaw(2.0)): Boost's sqrt switches the rounding mode downward and back for the
// lower bound (two fesetround, ~30 ns each), and g++ 12 -O2 -frounding-math may compute the
// two bounds of a point interval's sqrt with ONE sqrtsd in the downward window (seen in
// Quadrotor16Model::f and in tests/interval), giving [RD, RD], which misses sqrt 2.
inline IntervalRaw sqrt2_interval() { return IntervalRaw(0x1.6a09e667f3bccp+0, 0x1.6a09e667f3bcdp+0); }

// sin and cos of n intervals x[0..n) together: s[k] encloses sin over x[k], c[k] cos over
// x[k]. Only under an active RoundingGuard (like every IntervalRaw operation). Sound by the
// same argument as WidenedTransc, but not Boost's algorithm (which computes sin(x) as
// cos(x - pi/2) and reduces the argument by 2 pi in interval arithmetic, so it calls libm on
// perturbed arguments) and cheaper:
//  - libm is called on the exact endpoints l and u, so |libm - true| <= 1 ulp (glibc's
//    documented bound) and the true value lies in [down(v), up(v)] (WidenedTransc, 1 ulp);
//  - between two consecutive multiples of pi/2 both functions are monotone, so over [l, u]
//    their range is the hull of the endpoint values plus the extreme values (+-1) at the
//    multiples b pi/2 inside [l, u]: sin is 1 at b = 1 mod 4 and -1 at b = 3, cos is 1 at
//    b = 0 and -1 at b = 2. Those b are found rigorously: every such b lies in
//    [ceil(L), floor(U)] with L <= l / (pi/2) <= ... <= u / (pi/2) <= U computed in interval
//    arithmetic with Boost's enclosure of pi/2 (a b that is only possibly inside adds its
//    extreme value: wider, still an enclosure); four or more candidates give [-1, 1];
//  - glibc's sin/cos switch the FPU to round-to-nearest and back on every call when it rounds
//    upward (that switch is most of their cost inside a guard): all 2n libm calls are made
//    in ONE round-to-nearest window instead (the result is the same in either mode; a libm
//    that honoured the mode would still be within 1 ulp in round-to-nearest). The window
//    holds only libm calls: the endpoints are read before and widened after, and the calls
//    (sincos, as sin and cos in one) cannot be moved across the mode switch (an opaque call
//    or a volatile asm with a memory clobber, detail::NearestWindow).
// Non-finite or empty intervals fall back to Boost's sin/cos.
inline void sin_cos(const IntervalRaw* x, size_t n, IntervalRaw* s, IntervalRaw* c) {
  constexpr size_t kChunk = 8;
  using W = detail::WidenedTransc<double>;
  if (n > kChunk) {
    for (size_t k = 0; k < n; k += kChunk) sin_cos(x + k, std::min(kChunk, n - k), s + k, c + k);
    return;
  }
  // extreme[k] bits: 1 sin reaches 1, 2 sin reaches -1, 4 cos reaches 1, 8 cos reaches -1.
  unsigned extreme[kChunk];
  bool general[kChunk];
  double end[2 * kChunk], sv[2 * kChunk], cv[2 * kChunk];
  size_t calls = 0;
  const IntervalRaw pi_half = bi::pi_half<IntervalRaw>();
  for (size_t k = 0; k < n; ++k) {
    const double l = x[k].lower(), u = x[k].upper();
    general[k] = std::isfinite(l) && std::isfinite(u) && l <= u;
    extreme[k] = 15u;
    if (!general[k]) continue;
    const double lq = (IntervalRaw(l) / pi_half).lower();  // <= l / (pi/2)
    const double uq = (IntervalRaw(u) / pi_half).upper();  // >= u / (pi/2)
    if (!(std::fabs(lq) < 0x1p50 && std::fabs(uq) < 0x1p50)) continue;
    const double b_lo = std::ceil(lq), b_hi = std::floor(uq);  // exact
    if (b_hi - b_lo >= 3.0) continue;                          // exact: small integers
    unsigned e = 0;
    for (double b = b_lo; b <= b_hi; b += 1.0) {
      const long long m = ((static_cast<long long>(b) % 4) + 4) % 4;
      e |= m == 0 ? 4u : m == 1 ? 1u : m == 2 ? 8u : 2u;
    }
    extreme[k] = e;
    if (e == 15u) continue;
    end[calls++] = l;
    end[calls++] = u;
  }
  if (calls > 0) {
    const detail::NearestWindow window;
    for (size_t j = 0; j < calls; ++j) ::sincos(end[j], &sv[j], &cv[j]);
  }
  size_t j = 0;
  for (size_t k = 0; k < n; ++k) {
    if (!general[k]) {
      s[k] = sin(x[k]);
      c[k] = cos(x[k]);
      continue;
    }
    const unsigned e = extreme[k];
    if (e == 15u) {
      s[k] = IntervalRaw(-1.0, 1.0);
      c[k] = IntervalRaw(-1.0, 1.0);
      continue;
    }
    auto hull = [](double a, double b, bool max_one, bool min_one) {
      const double lo = min_one ? -1.0 : std::max(-1.0, std::min(W::down(a), W::down(b)));
      const double hi = max_one ? 1.0 : std::min(1.0, std::max(W::up(a), W::up(b)));
      return IntervalRaw(lo, hi);
    };
    s[k] = hull(sv[j], sv[j + 1], e & 1u, e & 2u);
    c[k] = hull(cv[j], cv[j + 1], e & 4u, e & 8u);
    j += 2;
  }
}

inline IntervalRaw from_abi(const cavern_interval& v) { return IntervalRaw(v.lo, v.hi); }
inline cavern_interval to_abi(const IntervalRaw& v) { return {v.lower(), v.upper()}; }

}  // namespace cavern

#endif  // CAVERN_INTERVAL_HPP
