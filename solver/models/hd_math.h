#pragma once
// exp, expm1 and cbrt that give the same bits on the host and on the device. The C library's
// (glibc: table-driven, with an FMA variant picked at run time by the CPU) and CUDA's (libdevice,
// written with FMA) are both accurate to about one ulp but round differently in a fraction of the
// cases, so a law that calls std::exp cannot give the CPU's numbers bit for bit on a GPU. These
// are fdlibm's algorithms (Sun, 1993: e_exp.c, s_expm1.c, s_cbrt.c; errors < 1 ulp, < 1 ulp and
// < 0.667 ulp) written with + - * / and exact bit operations only, so that with FMA contraction
// off (the solver's CUDA build, -fmad=false, and the host's x86-64-v2 target) both sides perform
// the same IEEE operations on the same values. Plain functions, host and device.
#include <cstdint>
#include <cstring>

#include "solver/hd.h"

namespace pbpm {
namespace hdmath {

PBPM_HD std::uint64_t bits(double x) {
#if defined(__CUDA_ARCH__)
  return static_cast<std::uint64_t>(__double_as_longlong(x));
#else
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
#endif
}
PBPM_HD double fromBits(std::uint64_t u) {
#if defined(__CUDA_ARCH__)
  return __longlong_as_double(static_cast<long long>(u));
#else
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
#endif
}
PBPM_HD std::uint32_t high(double x) { return static_cast<std::uint32_t>(bits(x) >> 32); }
PBPM_HD std::uint32_t low(double x) { return static_cast<std::uint32_t>(bits(x)); }
PBPM_HD double withHigh(double x, std::uint32_t hi) {
  return fromBits((std::uint64_t(hi) << 32) | (bits(x) & 0xffffffffull));
}
PBPM_HD double withLow(double x, std::uint32_t lo) { return fromBits((bits(x) & ~0xffffffffull) | lo); }
// x * 2^k by adding k to the exponent field (x normal and the result normal).
PBPM_HD double addExponent(double x, int k) {
  return fromBits(bits(x) + (static_cast<std::uint64_t>(static_cast<std::int64_t>(k)) << 52));
}
PBPM_HD double infinity() { return fromBits(0x7ff0000000000000ull); }

inline constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 0x3fe62e42 fee00000
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;  // 0x3dea39ef 35793c76
inline constexpr double kInvLn2 = 1.44269504088896338700e+00;
inline constexpr double kExpOverflow = 7.09782712893383973096e+02;
inline constexpr double kExpUnderflow = -7.45133219101941108420e+02;
inline constexpr double kTwoM1000 = 9.33263618503218878990e-302;  // 2^-1000

}  // namespace hdmath

// e^x (fdlibm e_exp.c).
PBPM_HD double hdExp(double x) {
  using namespace hdmath;
  constexpr double P1 = 1.66666666666666019037e-01, P2 = -2.77777777770155933842e-03,
                   P3 = 6.61375632143793436117e-05, P4 = -1.65339022054652515390e-06,
                   P5 = 4.13813679705723846039e-08;
  std::uint32_t hx = high(x);
  const int xsb = static_cast<int>(hx >> 31);
  hx &= 0x7fffffffu;
  if (hx >= 0x40862E42u) {  // |x| >= 709.78
    if (hx >= 0x7ff00000u) {
      if (((hx & 0xfffffu) | low(x)) != 0) return x + x;  // NaN
      return xsb == 0 ? x : 0.0;                          // exp(+-inf) = inf, 0
    }
    if (x > kExpOverflow) return infinity();
    if (x < kExpUnderflow) return 0.0;
  }
  double hi = 0, lo = 0;
  int k = 0;
  if (hx > 0x3fd62e42u) {    // |x| > 0.5 ln2
    if (hx < 0x3FF0A2B2u) {  // and < 1.5 ln2
      hi = xsb == 0 ? x - kLn2Hi : x + kLn2Hi;
      lo = xsb == 0 ? kLn2Lo : -kLn2Lo;
      k = 1 - xsb - xsb;
    } else {
      k = static_cast<int>(kInvLn2 * x + (xsb == 0 ? 0.5 : -0.5));
      const double t = k;
      hi = x - t * kLn2Hi;  // exact
      lo = t * kLn2Lo;
    }
    x = hi - lo;
  } else if (hx < 0x3e300000u) {  // |x| < 2^-28
    return 1.0 + x;
  }
  const double t = x * x;
  const double c = x - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))));
  if (k == 0) return 1.0 - ((x * c) / (c - 2.0) - x);
  const double y = 1.0 - ((lo - (x * c) / (2.0 - c)) - hi);
  if (k >= -1021) return addExponent(y, k);
  return addExponent(y, k + 1000) * kTwoM1000;
}

// e^x - 1, accurate for small |x| too (fdlibm s_expm1.c).
PBPM_HD double hdExpm1(double x) {
  using namespace hdmath;
  constexpr double Q1 = -3.33333333333331316428e-02, Q2 = 1.58730158725481460165e-03,
                   Q3 = -7.93650757867487942473e-05, Q4 = 4.00821782732936239552e-06,
                   Q5 = -2.01099218183624371326e-07;
  std::uint32_t hx = high(x);
  const bool negative = (hx & 0x80000000u) != 0;
  hx &= 0x7fffffffu;
  if (hx >= 0x4043687Au) {    // |x| >= 56 ln2
    if (hx >= 0x40862E42u) {  // |x| >= 709.78
      if (hx >= 0x7ff00000u) {
        if (((hx & 0xfffffu) | low(x)) != 0) return x + x;  // NaN
        return negative ? -1.0 : x;                        // expm1(+-inf) = -1, inf
      }
      if (x > kExpOverflow) return infinity();
    }
    if (negative) return -1.0;  // x < -56 ln2
  }
  double hi = 0, lo = 0, c = 0;
  int k = 0;
  if (hx > 0x3fd62e42u) {    // |x| > 0.5 ln2
    if (hx < 0x3FF0A2B2u) {  // and < 1.5 ln2
      if (!negative) {
        hi = x - kLn2Hi, lo = kLn2Lo, k = 1;
      } else {
        hi = x + kLn2Hi, lo = -kLn2Lo, k = -1;
      }
    } else {
      k = static_cast<int>(kInvLn2 * x + (negative ? -0.5 : 0.5));
      const double t = k;
      hi = x - t * kLn2Hi;  // exact
      lo = t * kLn2Lo;
    }
    x = hi - lo;
    c = (hi - x) - lo;
  } else if (hx < 0x3c900000u) {  // |x| < 2^-54
    return x;
  }
  const double hfx = 0.5 * x;
  const double hxs = x * hfx;
  const double r1 = 1.0 + hxs * (Q1 + hxs * (Q2 + hxs * (Q3 + hxs * (Q4 + hxs * Q5))));
  double t = 3.0 - r1 * hfx;
  double e = hxs * ((r1 - t) / (6.0 - x * t));
  if (k == 0) return x - (x * e - hxs);  // c is 0
  e = (x * (e - c) - c);
  e -= hxs;
  if (k == -1) return 0.5 * (x - e) - 0.5;
  if (k == 1) {
    if (x < -0.25) return -2.0 * (e - (x + 0.5));
    return 1.0 + 2.0 * (x - e);
  }
  if (k <= -2 || k > 56) {  // exp(x) - 1 suffices
    const double y = addExponent(1.0 - (e - x), k);
    return y - 1.0;
  }
  if (k < 20) {
    t = fromBits(std::uint64_t(0x3ff00000u - (0x200000u >> k)) << 32);  // 1 - 2^-k
    return addExponent(t - (e - x), k);
  }
  t = fromBits(std::uint64_t(static_cast<std::uint32_t>(0x3ff - k) << 20) << 32);  // 2^-k
  return addExponent((x - (e + t)) + 1.0, k);
}

// The real cube root (fdlibm s_cbrt.c).
PBPM_HD double hdCbrt(double x) {
  using namespace hdmath;
  constexpr std::uint32_t B1 = 715094163u, B2 = 696219795u;
  constexpr double C = 5.42857142857142815906e-01, D = -7.05306122448979611050e-01,
                   E = 1.41428571428571436819e+00, F = 1.60714285714285720630e+00,
                   G = 3.57142857142857150787e-01;
  std::uint32_t hx = high(x);
  const std::uint32_t sign = hx & 0x80000000u;
  hx ^= sign;
  if (hx >= 0x7ff00000u) return x + x;      // NaN, inf
  if ((hx | low(x)) == 0) return x;         // +-0
  x = withHigh(x, hx);                      // |x|
  double t = 0.0;
  if (hx < 0x00100000u) {                   // subnormal
    t = withHigh(0.0, 0x43500000u);         // 2^54
    t *= x;
    t = withHigh(t, high(t) / 3 + B2);
  } else {
    t = withHigh(0.0, hx / 3 + B1);
  }
  // to 23 bits
  double r = t * t / x;
  double s = C + r * t;
  t *= G + F / (s + E + D / s);
  // chopped to 20 bits and made larger than cbrt(x)
  t = withLow(t, 0);
  t = withHigh(t, high(t) + 1);
  // one Newton step to 53 bits (error < 0.667 ulp)
  s = t * t;  // exact
  r = x / s;
  const double w = t + t;
  r = (r - t) / (w + r);
  t = t + t * r;
  return withHigh(t, high(t) | sign);
}

}  // namespace pbpm
