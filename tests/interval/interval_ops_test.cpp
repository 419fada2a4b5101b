// Operation-level enclosure test of the SDK's interval type.
//
// For 100,000 random operand intervals per operation, +, -, x, / and sin, cos must enclose the
// exact result at every corner of the operands (the exact image's extremes for +, -, x, / are
// among the corners). The exact result is represented without rounding: for + and - by the
// TwoSum error term, for x by fma(a, b, -p), for / by the fma residual a - q b (whose sign,
// times sign(b), is the sign of a/b - q); sin and cos are compared with the long double
// reference (64-bit significand, 2^11 times finer than a double ulp).
//
// The same test, run on the paper's policy save_state<rounded_transc_exact<double>>, must find
// misses: that proves the test can catch a type that does not enclose (FACTS.md: that policy
// does no outward rounding at all). Compiled with -frounding-math.
#include <gtest/gtest.h>

#include <boost/numeric/interval.hpp>
#include <algorithm>
#include <bit>
#include <cavern/interval.hpp>
#include <cfenv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

namespace cavern {
namespace {

namespace bi = boost::numeric::interval_lib;

using PaperInterval =
    boost::numeric::interval<double, bi::policies<bi::save_state<bi::rounded_transc_exact<double>>,
                                                  bi::checking_base<double>>>;

// How each type is meant to be used, and whether it must enclose.
struct CavernProtected {
  using I = Interval;
  static constexpr bool kGuard = false;
  static constexpr bool kRigorous = true;
};
struct CavernRaw {
  using I = IntervalRaw;
  static constexpr bool kGuard = true;  // IntervalRaw is only valid under a RoundingGuard
  static constexpr bool kRigorous = true;
};
struct Paper {
  using I = PaperInterval;
  static constexpr bool kGuard = false;
  static constexpr bool kRigorous = false;
};

enum class Op { kAdd, kSub, kMul, kDiv, kSin, kCos };

struct Operands {
  double a_lo, a_hi, b_lo, b_hi;
};
struct Result {
  double lo, hi;
};

// An exact real number s + e (|e| at most half an ulp of s) known through s and sign(e).
struct Exact {
  double s;
  int sign;
};

bool encloses(const Result& r, const Exact& x) {
  const bool lo_ok = r.lo < x.s || (r.lo == x.s && x.sign >= 0);
  const bool hi_ok = r.hi > x.s || (r.hi == x.s && x.sign <= 0);
  return lo_ok && hi_ok;
}

int sign_of(double v) { return (v > 0) - (v < 0); }

// Exact a op b in round-to-nearest (the caller holds no guard).
Exact exact(Op op, double a, double b) {
  switch (op) {
    case Op::kAdd:
    case Op::kSub: {
      const double bb = op == Op::kAdd ? b : -b;
      const double s = a + bb;
      const double v = s - a;
      const double e = (a - (s - v)) + (bb - v);  // TwoSum
      return {s, sign_of(e)};
    }
    case Op::kMul: {
      const double p = a * b;
      return {p, sign_of(std::fma(a, b, -p))};
    }
    default: {
      const double q = a / b;
      const double r = std::fma(-q, b, a);  // a - q b, exact
      return {q, sign_of(r) * sign_of(b)};
    }
  }
}

// A random double: uniform significand, exponent in [-30, 30], random sign.
double random_double(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> mant(1.0, 2.0);
  std::uniform_int_distribution<int> ex(-30, 30);
  const double v = std::ldexp(mant(rng), ex(rng));
  return (rng() & 1) ? -v : v;
}

// [v, v + |v| * w] with w = 0 a quarter of the time, else log-uniform in [2^-52, 2^-1].
void random_interval(std::mt19937_64& rng, double v, double& lo, double& hi) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  lo = v;
  hi = (rng() % 4 == 0)
           ? v
           : v + std::fabs(v) * std::ldexp(uni(rng), -1 - static_cast<int>(rng() % 52));
}

template <class Traits>
class IntervalOpsTest : public ::testing::Test {
 protected:
  static constexpr int kSamples = 100000;

  // Returns the number of samples whose result misses an exact corner value.
  long misses(Op op) {
    using I = typename Traits::I;
    std::mt19937_64 rng(0x5EED0000u + static_cast<unsigned>(op));
    std::vector<Operands> in(kSamples);
    for (auto& o : in) {
      if (op == Op::kSin || op == Op::kCos) {
        std::uniform_real_distribution<double> x(-20.0, 20.0);
        random_interval(rng, x(rng), o.a_lo, o.a_hi);
        o.b_lo = o.b_hi = 0.0;
      } else {
        random_interval(rng, random_double(rng), o.a_lo, o.a_hi);
        random_interval(rng, random_double(rng), o.b_lo, o.b_hi);  // never contains 0
      }
    }
    std::vector<Result> out(kSamples);
    auto evaluate = [&] {
      for (int k = 0; k < kSamples; ++k) {
        const I a(in[k].a_lo, in[k].a_hi), b(in[k].b_lo, in[k].b_hi);
        I r;
        switch (op) {
          case Op::kAdd:
            r = a + b;
            break;
          case Op::kSub:
            r = a - b;
            break;
          case Op::kMul:
            r = a * b;
            break;
          case Op::kDiv:
            r = a / b;
            break;
          case Op::kSin:
            r = sin(a);
            break;
          case Op::kCos:
            r = cos(a);
            break;
        }
        out[k] = {r.lower(), r.upper()};
      }
    };
    if constexpr (Traits::kGuard) {
      RoundingGuard guard;
      evaluate();
    } else {
      evaluate();
    }

    // References in round-to-nearest, outside any guard.
    long miss = 0;
    for (int k = 0; k < kSamples; ++k) {
      const Operands& o = in[k];
      bool ok = true;
      if (op == Op::kSin || op == Op::kCos) {
        const double mid = std::clamp(0.5 * (o.a_lo + o.a_hi), o.a_lo, o.a_hi);
        for (double x : {o.a_lo, mid, o.a_hi}) {
          const long double ref = op == Op::kSin ? sinl(static_cast<long double>(x))
                                                 : cosl(static_cast<long double>(x));
          ok = ok && static_cast<long double>(out[k].lo) <= ref &&
               ref <= static_cast<long double>(out[k].hi);
        }
      } else {
        for (double a : {o.a_lo, o.a_hi})
          for (double b : {o.b_lo, o.b_hi}) ok = ok && encloses(out[k], exact(op, a, b));
      }
      miss += !ok;
    }
    return miss;
  }

  void check(Op op) {
    const long m = misses(op);
    RecordProperty("misses", std::to_string(m));
    if constexpr (Traits::kRigorous) {
      EXPECT_EQ(m, 0) << "of " << kSamples;
    } else {
      // The test must be able to catch a non-enclosing type.
      EXPECT_GT(m, kSamples / 100) << "a non-enclosing policy went unnoticed";
    }
  }
};

using Policies = ::testing::Types<CavernProtected, CavernRaw, Paper>;

class PolicyNames {
 public:
  template <class T>
  static std::string GetName(int) {
    if (std::is_same_v<T, CavernProtected>) return "cavern_Interval";
    if (std::is_same_v<T, CavernRaw>) return "cavern_IntervalRaw";
    return "paper_rounded_transc_exact";
  }
};

TYPED_TEST_SUITE(IntervalOpsTest, Policies, PolicyNames);

TYPED_TEST(IntervalOpsTest, Add) { this->check(Op::kAdd); }
TYPED_TEST(IntervalOpsTest, Sub) { this->check(Op::kSub); }
TYPED_TEST(IntervalOpsTest, Mul) { this->check(Op::kMul); }
TYPED_TEST(IntervalOpsTest, Div) { this->check(Op::kDiv); }
TYPED_TEST(IntervalOpsTest, Sin) { this->check(Op::kSin); }
TYPED_TEST(IntervalOpsTest, Cos) { this->check(Op::kCos); }

// The checker itself: an exact representable result is enclosed by the point interval, an
// inexact one is not.
TEST(IntervalOpsChecker, DetectsZeroWidthInexactResults) {
  const Exact one_third = exact(Op::kDiv, 1.0, 3.0);
  EXPECT_NE(one_third.sign, 0);
  EXPECT_FALSE(encloses({one_third.s, one_third.s}, one_third));
  EXPECT_TRUE(encloses(
      {std::nextafter(one_third.s, -INFINITY), std::nextafter(one_third.s, INFINITY)}, one_third));
  const Exact exact_sum = exact(Op::kAdd, 0.5, 0.25);
  EXPECT_EQ(exact_sum.sign, 0);
  EXPECT_TRUE(encloses({0.75, 0.75}, exact_sum));
  const Exact tiny = exact(Op::kAdd, 1.0, 1e-30);
  EXPECT_EQ(tiny.s, 1.0);
  EXPECT_EQ(tiny.sign, 1);
  EXPECT_FALSE(encloses({1.0, 1.0}, tiny));
  EXPECT_TRUE(encloses({1.0, std::nextafter(1.0, 2.0)}, tiny));
}

// cavern::sin_cos (libm on the exact endpoints plus the extreme values at the multiples of pi/2
// inside, one rounding-mode switch per call): on 100,000 random intervals of three kinds
// (attitude-like boxes around 0, arbitrary boxes in [-20, 20] up to 8 wide, boxes whose
// endpoints are within a few ulps of a multiple of pi/2), sin and cos must enclose the long
// double reference at both endpoints, the midpoint and every multiple of pi/2 inside (where
// the extreme value is reached). The same references miss the hull of the endpoint values
// alone on many samples: the extremes are exercised. Also: the FPU rounds upward again after
// the call, non-finite inputs give Boost's result, and sqrt2_interval() is [RD, RU] of sqrt 2.
TEST(IntervalSinCos, EnclosesSinAndCosIncludingExtremes) {
  constexpr int kSamples = 100000;
  std::mt19937_64 rng(0x5EEDC05u);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<IntervalRaw> x(kSamples), s(kSamples), c(kSamples);
  std::vector<double> lo(kSamples), hi(kSamples);
  for (int k = 0; k < kSamples; ++k) {
    double l = 0, u = 0;
    switch (k % 3) {
      case 0: {  // around 0, up to 0.1 rad wide
        l = -0.05 * uni(rng);
        u = l + 0.1 * std::ldexp(uni(rng), -static_cast<int>(rng() % 40));
        break;
      }
      case 1: {
        l = -20.0 + 40.0 * uni(rng);
        u = (rng() % 4 == 0) ? l : l + 8.0 * std::ldexp(uni(rng), -static_cast<int>(rng() % 50));
        break;
      }
      default: {  // an endpoint a few ulps from b pi/2
        const int b = static_cast<int>(rng() % 25) - 12;
        const double m = b * (M_PI / 2);
        const double e = std::ldexp(static_cast<double>(static_cast<int>(rng() % 9) - 4), -52) *
                         std::max(1.0, std::fabs(m));
        const double w = (rng() % 3 == 0) ? 0.0 : std::ldexp(uni(rng), -static_cast<int>(rng() % 50));
        if (rng() & 1) {
          l = m + e;
          u = l + w;
        } else {
          u = m + e;
          l = u - w;
        }
        break;
      }
    }
    lo[k] = l;
    hi[k] = u;
  }
  {
    RoundingGuard guard;
    for (int k = 0; k < kSamples; ++k) x[k] = IntervalRaw(lo[k], hi[k]);
    // Calls of 1 to 5 intervals, as the vehicles use it.
    for (int k = 0; k < kSamples;) {
      const int n = std::min<int>(1 + static_cast<int>(rng() % 5), kSamples - k);
      sin_cos(&x[k], static_cast<size_t>(n), &s[k], &c[k]);
      k += n;
    }
    EXPECT_EQ(std::fegetround(), FE_UPWARD);
  }
  // sqrt2_interval() = [RD(sqrt 2), RU(sqrt 2)]: lo^2 < 2 < hi^2 exactly (fma residuals, in
  // round-to-nearest) and hi is the next double after lo.
  const double s2lo = sqrt2_interval().lower(), s2hi = sqrt2_interval().upper();
  EXPECT_LT(std::fma(s2lo, s2lo, -2.0), 0.0);
  EXPECT_GT(std::fma(s2hi, s2hi, -2.0), 0.0);
  EXPECT_EQ(s2hi, std::nextafter(s2lo, INFINITY));
  const long double pi_half = 1.5707963267948966192313216916397514L;
  long misses = 0, endpoint_hull_misses = 0;
  for (int k = 0; k < kSamples; ++k) {
    std::vector<long double> pts{lo[k], hi[k], 0.5L * lo[k] + 0.5L * hi[k]};
    for (long double b = std::ceil(lo[k] / pi_half); b * pi_half <= hi[k]; b += 1) {
      if (b * pi_half >= lo[k]) pts.push_back(b * pi_half);
    }
    const long double sl = sinl(lo[k]), su = sinl(hi[k]), cl = cosl(lo[k]), cu = cosl(hi[k]);
    bool ok = true, hull_ok = true;
    for (long double p : pts) {
      const long double sv = sinl(p), cv = cosl(p);
      ok = ok && s[k].lower() <= sv && sv <= s[k].upper() && c[k].lower() <= cv &&
           cv <= c[k].upper();
      hull_ok = hull_ok && std::min(sl, su) <= sv && sv <= std::max(sl, su) &&
                std::min(cl, cu) <= cv && cv <= std::max(cl, cu);
    }
    ok = ok && s[k].lower() >= -1 && s[k].upper() <= 1 && c[k].lower() >= -1 && c[k].upper() <= 1;
    if (!ok && misses < 5)
      ADD_FAILURE() << std::hexfloat << "[" << lo[k] << ", " << hi[k] << "]: sin ["
                    << s[k].lower() << ", " << s[k].upper() << "], cos [" << c[k].lower() << ", "
                    << c[k].upper() << "]";
    misses += !ok;
    endpoint_hull_misses += !hull_ok;
  }
  EXPECT_EQ(misses, 0) << "of " << kSamples;
  EXPECT_GT(endpoint_hull_misses, kSamples / 50) << "the extremes were not exercised";

  // Non-finite or empty: Boost's sin/cos.
  RoundingGuard guard;
  const IntervalRaw bad[2] = {IntervalRaw(0.0, INFINITY), IntervalRaw(-INFINITY, 1.0)};
  IntervalRaw bs[2], bc[2];
  sin_cos(bad, 2, bs, bc);
  for (int k = 0; k < 2; ++k) {
    const IntervalRaw rs = sin(bad[k]), rc = cos(bad[k]);
    EXPECT_TRUE(bs[k].lower() == rs.lower() || (std::isnan(bs[k].lower()) && std::isnan(rs.lower())));
    EXPECT_TRUE(bc[k].upper() == rc.upper() || (std::isnan(bc[k].upper()) && std::isnan(rc.upper())));
  }
}

// sin_cos's round-to-nearest window (detail::NearestWindow: MXCSR alone on x86-64) gives libm
// the same bits as a window made with fesetround, on arguments of every magnitude (the large
// ones take glibc's slow range reduction), and restores the caller's mode (both the C mode and
// MXCSR: an interval operation after it must round upward again).
TEST(IntervalSinCos, NearestWindowGivesFesetroundsLibmBits) {
  std::mt19937_64 rng(0x51CC05u);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  RoundingGuard guard;
  long differ = 0;
  for (int k = 0; k < 200000; ++k) {
    double x = uni(rng);
    switch (k % 5) {
      case 1:
        x *= 10;
        break;
      case 2:
        x *= 1e6;
        break;
      case 3:
        x = std::ldexp(x, static_cast<int>(rng() % 1000));
        break;
      case 4:
        x = std::ldexp(x, -static_cast<int>(rng() % 1000));
        break;
      default:
        break;
    }
    double s1 = 0, c1 = 0, s2 = 0, c2 = 0;
    {
      const int mode = std::fegetround();
      std::fesetround(FE_TONEAREST);
      ::sincos(x, &s1, &c1);
      std::fesetround(mode);
    }
    {
      const detail::NearestWindow window;
      ::sincos(x, &s2, &c2);
    }
    if (std::bit_cast<std::uint64_t>(s1) != std::bit_cast<std::uint64_t>(s2) ||
        std::bit_cast<std::uint64_t>(c1) != std::bit_cast<std::uint64_t>(c2))
      ++differ;
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(std::fegetround(), FE_UPWARD);
  // Upward rounding is back in effect for SSE arithmetic: 1 + 2^-60 rounds up to next(1).
  volatile double tiny = 0x1p-60;
  const double one_up = 1.0 + tiny;
  EXPECT_GT(one_up, 1.0);
}

// The widening's inline next-double (WidenedTransc::down/up) is std::nextafter toward -inf/+inf.
TEST(IntervalWidening, DownAndUpAreNextafter) {
  using W = detail::WidenedTransc<double>;
  const double inf = INFINITY, dmax = std::numeric_limits<double>::max(),
               dmin = std::numeric_limits<double>::denorm_min(),
               nmin = std::numeric_limits<double>::min();
  std::vector<double> v{0.0, -0.0, dmin, -dmin, nmin, -nmin, 1.0, -1.0, dmax, -dmax, inf, -inf};
  std::mt19937_64 rng(0x5EEDA17u);
  for (int k = 0; k < 100000; ++k) v.push_back(std::bit_cast<double>(rng()));
  for (double x : v) {
    if (std::isnan(x)) continue;
    const double d = W::down(x), u = W::up(x);
    const double rd = std::nextafter(x, -inf), ru = std::nextafter(x, inf);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(d), std::bit_cast<std::uint64_t>(rd)) << std::hexfloat << x;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(u), std::bit_cast<std::uint64_t>(ru)) << std::hexfloat << x;
  }
  EXPECT_TRUE(std::isnan(W::down(NAN)));
  EXPECT_TRUE(std::isnan(W::up(NAN)));
}

}  // namespace
}  // namespace cavern
