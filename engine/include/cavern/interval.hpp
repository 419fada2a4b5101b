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
#include <boost/numeric/interval.hpp>
#include <cmath>
#include <limits>

#include "cavern/plugin_abi.h"

namespace cavern {
namespace detail {

// Transcendental bounds: libm result widened outward by `Ulps` units in the last place.
template <class T, int Ulps = 1>
struct WidenedTransc : boost::numeric::interval_lib::rounded_arith_opp<T> {
  static T down(T v) {
    for (int i = 0; i < Ulps; ++i) v = std::nextafter(v, -std::numeric_limits<T>::infinity());
    return v;
  }
  static T up(T v) {
    for (int i = 0; i < Ulps; ++i) v = std::nextafter(v, std::numeric_limits<T>::infinity());
    return v;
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

inline IntervalRaw from_abi(const cavern_interval& v) { return IntervalRaw(v.lo, v.hi); }
inline cavern_interval to_abi(const IntervalRaw& v) { return {v.lower(), v.upper()}; }

}  // namespace cavern

#endif  // CAVERN_INTERVAL_HPP
