// The kernels' own sine, cosine, arctangent and angle wrap: branch-free, so that a loop over them
// vectorizes, and compiled without fused multiply-add, so that a SIMD lane and a scalar call give
// the same bits. Sine and cosine: Cody-Waite reduction by pi/2 in three parts and musl's (fdlibm's)
// polynomial kernels on [-pi/4, pi/4]; the quadrant picks the result by bit masks. Arctangent:
// fdlibm's intervals, each interval's reduction chosen by comparisons turned into 0.0 or 1.0.
#pragma once
#include <cmath>
#include <cstdint>
#include <cstring>

namespace fk {
// Internal linkage: kernels.cpp is compiled once per instruction set, and each copy must keep its
// own code (as inline functions the linker would keep one for both).
namespace {

constexpr double SINCOS_BIG = 1e5;  // beyond this the reduction loses digits: the C library serves
constexpr uint64_t ABS_MASK = 0x7fffffffffffffffULL;
constexpr uint64_t INF_BITS = 0x7ff0000000000000ULL;

inline uint64_t bits_of(double x) {
  uint64_t u;
  std::memcpy(&u, &x, 8);
  return u;
}
inline double double_of(uint64_t u) {
  double x;
  std::memcpy(&x, &u, 8);
  return x;
}

// cos and sin of x = n pi/2 + y0 + y1 (|y0 + y1| <= pi/4, y1 the tail): musl's (fdlibm's)
// kernels __sin(y0, y1, 1) and __cos(y0, y1), then the quadrant.
inline void sincos_reduced(double y0, double y1, uint64_t n, double& c, double& s) {
  const double z = y0 * y0;
  const double w = z * z;
  const double rs = 8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04 + z * 2.75573137070700676789e-06) +
                    z * w * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10);
  const double v = z * y0;
  const double sn = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * -1.66666666666666324348e-01);
  const double rc = z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 + z * 2.48015872894767294178e-05)) +
                    w * w * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11));
  const double hz = 0.5 * z;
  const double one_hz = 1.0 - hz;
  const double cs = one_hz + (((1.0 - one_hz) - hz) + (z * rc - y0 * y1));
  const bool odd = (n & 1) != 0;  // odd quadrants swap sine and cosine (a blend a lane)
  const double s0 = odd ? cs : sn, c0 = odd ? sn : cs;
  s = double_of(bits_of(s0) ^ ((n & 2) << 62));        // sine < 0 in quadrants 2, 3
  c = double_of(bits_of(c0) ^ (((n + 1) & 2) << 62));  // cosine < 0 in 1, 2
}

constexpr double ROUND_INT = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
constexpr double TWO_BY_PI = 0.63661977236758134308;
constexpr double PIO2_1 = 1.57079632673412561417e+00;  // pi/2's first 33 bits

// (cos x, sin x) for |x| < SINCOS_BIG.
inline void sincos_poly(double x, double& c, double& s) {
  const double kr = x * TWO_BY_PI + ROUND_INT;
  const double j = kr - ROUND_INT;
  const uint64_t n = bits_of(kr);  // the integer j in the low bits of the mantissa
  // x - j pi/2 as y0 + y1 (fdlibm's medium-range reduction): j pi/2's first two parts have 33
  // bits, so their products with |j| < 2^20 and the first difference are exact; the rounding of
  // the second difference is recovered (Knuth's two-sum) and carried in the tail y1 with the
  // third part, which keeps the result within an ulp where the reduced argument alone lost two.
  const double t = x - j * PIO2_1;
  const double u = j * 6.07710050630396597660e-11;
  const double a = t - u;
  const double bb = a - t;
  const double lo = ((t - (a - bb)) + (-u - bb)) - j * 2.02226624879595063154e-21;
  const double y0 = a + lo;
  const double y1 = (a - y0) + lo;
  sincos_reduced(y0, y1, n, c, s);
}

// (cos x, sin x) with fdlibm's one-step reduction (pi/2's tail as one double), and whether that
// step is exact enough to use: |j| <= 64 (|x| below about 100) and x not close to a multiple of
// pi/2. The step errs by about 1.3e-26 |j| at most; where |y0| >= 1.3e-8 |j| that is below 1e-18
// of the reduced argument, far under an ulp. Where it is true, the results are those of
// sincos_poly bit for bit on every value tested (85 million, among them the multiples of pi/2 up
// to 63,000 and their neighbours), for about two thirds of the work.
inline bool sincos_fast(double x, double& c, double& s) {
  const double kr = x * TWO_BY_PI + ROUND_INT;
  const double j = kr - ROUND_INT;
  const double t = x - j * PIO2_1;
  const double w = j * 6.07710050650619224932e-11;  // pi/2 - PIO2_1, rounded
  const double y0 = t - w;
  const double y1 = (t - y0) - w;
  sincos_reduced(y0, y1, bits_of(kr), c, s);
  const double aj = std::fabs(j);
  return std::fabs(y0) >= 1.3e-8 * aj && aj <= 64.0;
}

// (cos x, sin x) for any finite x: the polynomial, or the C library for |x| >= SINCOS_BIG.
inline void sincos_any(double x, double& c, double& s) {
  if (std::fabs(x) < SINCOS_BIG) {
    sincos_poly(x, c, s);
  } else {
    c = std::cos(x);
    s = std::sin(x);
  }
}

// (cos, sin) of n values: sincos_fast where it holds (a vector loop), sincos_any for the rest
// (a second pass, taken only where some value is near a multiple of pi/2 or large). Every path
// of the core takes a lane's sine and cosine from here, so a value gets the same bits whatever
// its neighbours in a block are.
inline void sincos_block(const double* v, int64_t n, double* c, double* s) {
  int64_t miss = 0;
#pragma GCC ivdep
  for (int64_t b = 0; b < n; ++b) miss += sincos_fast(v[b], c[b], s[b]) ? 0 : 1;
  if (miss == 0) return;
  for (int64_t b = 0; b < n; ++b) {
    double c1, s1;
    if (!sincos_fast(v[b], c1, s1)) sincos_any(v[b], c[b], s[b]);
  }
}

// atan(a) for finite a >= 0 (fdlibm's reduction intervals and polynomial).
inline double atan_nonnegative(double a) {
  const double f1 = a >= 0.4375 ? 1.0 : 0.0, f2 = a >= 0.6875 ? 1.0 : 0.0;
  const double f3 = a >= 1.1875 ? 1.0 : 0.0, f4 = a >= 2.4375 ? 1.0 : 0.0;
  const double d01 = f1 - f2, d12 = f2 - f3, d23 = f3 - f4;
  // t = (p*a + q) / (r*a + p): a, (2a - 1)/(2 + a), (a - 1)/(a + 1), (a - 1.5)/(1 + 1.5a), -1/a
  const double p = ((1.0 + f1) - f2) - f4;
  const double q = 0.5 * (f4 - f3) - f1;
  const double r = f1 + 0.5 * d23;
  const double hi = 1.57079632679489655800e+00 * f4 +
                    (9.82793723247329054082e-01 * d23 + (7.85398163397448278999e-01 * d12 + 4.63647609000806093515e-01 * d01));
  const double lo = 6.12323399573676603587e-17 * f4 +
                    (1.39033110312309984516e-17 * d23 + (3.06161699786838301793e-17 * d12 + 2.26987774529616870924e-17 * d01));
  const double t = (p * a + q) / (r * a + p);
  const double z = t * t, w = z * z;
  const double s1 = z * (3.33333333333329318027e-01 +
                         w * (1.42857142725034663711e-01 +
                              w * (9.09088713343650656196e-02 +
                                   w * (6.66107313738753120669e-02 +
                                        w * (4.97687799461593236017e-02 + w * 1.62858201153657823623e-02)))));
  const double s2 = w * (-1.99999999998764832476e-01 +
                         w * (-1.11111104054623557880e-01 +
                              w * (-7.69187620504482999495e-02 +
                                   w * (-5.83357013379057348645e-02 + w * -3.65315727442169155270e-02))));
  return hi - ((t * (s1 + s2) - lo) - t);
}

// atan2(y, x) for finite y and x (atan2(+-0, 0) is +-0), without branches.
inline double atan2_nb(double y, double x) {
  const double ay = std::fabs(y);
  const double zero_y = ay == 0.0 ? 1.0 : 0.0;
  double a = ay / (std::fabs(x) + zero_y);
  a = a < 1e300 ? a : 1e300;  // x = 0: inf, capped
  double z = atan_nonnegative(a);
  const double fx = x < 0.0 ? 1.0 : 0.0;
  z = fx * (3.14159265358979311600e+00 - (z - 1.2246467991473531772e-16)) + (1.0 - fx) * z;
  return std::copysign(z, y);
}

// a into (-pi, pi]: a + 2 pi floor(1/2 - a / (2 pi)).
inline double wrap_angle(double a) {
  const double two_pi = 6.283185307179586;
  return a + two_pi * std::floor(0.5 - a / two_pi);
}

}  // namespace
}  // namespace fk
