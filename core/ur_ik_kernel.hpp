// Closed-form UR inverse kinematics on blocks of poses: the formulas of kinematics/ur/ik.py's
// numpy path, each of the 8 branches (shoulder, wrist, elbow) checked with the hand-multiplied UR
// forward kinematics. Four stages, each a loop over the poses of a block (one SIMD lane each)
// whose body has no branch and no call into the C library (fmath.hpp's sine, cosine and
// arctangent; choices as products with 0.0 or 1.0, which are exact), so each stage vectorizes.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "fmath.hpp"
#include "simd.hpp"

namespace fk {
// Internal linkage: kernels.cpp is compiled once per instruction set, and each copy must keep its
// own code (as inline functions the linker would keep one for both).
namespace {

constexpr int64_t IK_BLOCK = 64;
constexpr int64_t IK_LANES = 4 * IK_BLOCK;  // a row of the scratch: per pose, shoulder or wrist branch
enum IkRow : int64_t {
  X0 = 0,  // 12 rows: the pose's top 3x4, row-major
  W0 = 12, W1, W2, OK, Q6, CQ6, SQ6,
  T1, C1, S1, NUM, DEN, H, RR, C5R, A5, SING, T6A,
  T5, C5, S5, C6, S6, T6, T234, C3, S3, A3C, AIM, LEAN,
  IK_ROWS
};
constexpr double IK_PI = 3.141592653589793;

struct UrDims {
  double d1, d4, d5, d6, a2, a3;
};

// 1.0 when UR FK from the joint angles' cosines and sines is within tolerance of the pose X
// (12 entries, row-major): squared position error <= tp2, squared Frobenius norm of the rotation
// difference <= tr2 = 8 sin^2(tol/2) (a rotation by theta is 2 sqrt 2 sin(theta/2) away).
inline double ur_reaches(const UrDims& D, double c1, double s1, double c2, double s2, double c3, double s3, double c4,
                         double s4, double c5, double s5, double c6, double s6, const double* X, double tp2,
                         double tr2) {
  const double c23 = c2 * c3 - s2 * s3, s23 = s2 * c3 + c2 * s3;
  const double c234 = c23 * c4 - s23 * s4, s234 = s23 * c4 + c23 * s4;
  const double r00 = c234 * c5 * c6 - s234 * s6, r01 = -c234 * c5 * s6 - s234 * c6, r02 = -c234 * s5;
  const double r10 = s234 * c5 * c6 + c234 * s6, r11 = -s234 * c5 * s6 + c234 * c6, r12 = -s234 * s5;
  const double r20 = s5 * c6, r21 = -s5 * s6, r22 = c5;
  const double p0 = D.a2 * c2 + D.a3 * c23 - D.d6 * s5 * c234 + D.d5 * s234;
  const double p1 = D.a2 * s2 + D.a3 * s23 - D.d6 * s5 * s234 - D.d5 * c234;
  const double p2 = D.d4 + D.d6 * c5;
  auto sq = [](double x) { return x * x; };
  const double dp2 = sq(c1 * p0 + s1 * p2 - X[3]) + sq(s1 * p0 - c1 * p2 - X[7]) + sq(D.d1 + p1 - X[11]);
  const double dr2 = sq(c1 * r00 + s1 * r20 - X[0]) + sq(c1 * r01 + s1 * r21 - X[1]) + sq(c1 * r02 + s1 * r22 - X[2]) +
                     sq(s1 * r00 - c1 * r20 - X[4]) + sq(s1 * r01 - c1 * r21 - X[5]) + sq(s1 * r02 - c1 * r22 - X[6]) +
                     sq(r10 - X[8]) + sq(r11 - X[9]) + sq(r12 - X[10]);
  return (dp2 <= tp2 ? 1.0 : 0.0) * (dr2 <= tr2 ? 1.0 : 0.0);
}

// All 8 branches of the poses T (nb, 4, 4) into Q (nb, 8, 6) and V (nb, 8); S has IK_ROWS *
// IK_LANES doubles, QS 48 * IK_BLOCK, VS 8 * IK_BLOCK.
inline void ur_ik_block(const UrDims& D, const double* T, const double* q6_ref, int64_t nb, double tp2, double tr2,
                        double* S, double* QS, double* VS) {
  auto R = [&](int64_t r) { return S + r * IK_LANES; };
  int64_t b0 = 0;  // the pose's top rows into column form
#if defined(FK_HAVE_AVX2)
  for (; b0 + 4 <= nb; b0 += 4)
    for (int64_t k = 0; k < 12; k += 4) {
      __m256d c[4];
      const double* t = T + 16 * b0 + k;
      transpose4(t, t + 16, t + 32, t + 48, c);
      for (int i = 0; i < 4; ++i) _mm256_storeu_pd(R(X0 + k + i) + b0, c[i]);
    }
#endif
  for (int64_t k = 0; k < 12; ++k) {
    double* d = R(X0 + k);
    for (int64_t b = b0; b < nb; ++b) d[b] = T[16 * b + k];
  }
  // The rows of S are disjoint: no iteration of a stage's loop reads what another writes.
#pragma GCC ivdep
  for (int64_t b = 0; b < nb; ++b) {  // the wrist centre; theta1 = base +- phi + pi/2
    const double w0 = R(X0 + 3)[b] - D.d6 * R(X0 + 2)[b];
    const double w1 = R(X0 + 7)[b] - D.d6 * R(X0 + 6)[b];
    const double w2 = R(X0 + 11)[b] - D.d6 * R(X0 + 10)[b];
    R(W0)[b] = w0, R(W1)[b] = w1, R(W2)[b] = w2;
    const double rw = std::sqrt(w0 * w0 + w1 * w1);
    R(OK)[b] = rw >= std::fabs(D.d4) * (1 - 1e-14) ? 1.0 : 0.0;
    const double ratio = std::min(std::max(D.d4 / (rw + (rw == 0.0 ? 1.0 : 0.0)), -1.0), 1.0);
    const double phi = atan2_nb(std::sqrt((1.0 - ratio) * (1.0 + ratio)), ratio);  // acos(ratio)
    const double base = atan2_nb(w1, w0);
    R(T1)[b] = base + phi + IK_PI / 2;
    R(T1)[IK_BLOCK + b] = base - phi + IK_PI / 2;
    const double q6 = q6_ref[b];
    R(Q6)[b] = q6;
    sincos_poly(q6, R(CQ6)[b], R(SQ6)[b]);
  }
  for (int64_t si = 0; si < 2; ++si)  // per shoulder branch: theta5 = +-atan2(h, c5r), theta6 = atan2(num, den)
#pragma GCC ivdep
    for (int64_t b = 0; b < nb; ++b) {
      const int64_t k = si * IK_BLOCK + b;
      double c1, s1;
      sincos_poly(R(T1)[k], c1, s1);
      const double num = R(X0 + 5)[b] * c1 - R(X0 + 1)[b] * s1;
      const double den = R(X0 + 0)[b] * s1 - R(X0 + 4)[b] * c1;
      const double c5r = R(X0 + 2)[b] * s1 - R(X0 + 6)[b] * c1;
      const double h = std::sqrt(num * num + den * den);
      const double rr = std::sqrt(h * h + c5r * c5r);
      const double fs = h < 1e-12 * rr ? 1.0 : 0.0;  // the wrist singularity: theta6 is the reference
      R(C1)[k] = c1, R(S1)[k] = s1, R(NUM)[k] = num, R(DEN)[k] = den, R(H)[k] = h, R(RR)[k] = rr;
      R(C5R)[k] = c5r, R(A5)[k] = atan2_nb(h, c5r), R(SING)[k] = fs;
      R(T6A)[k] = fs * R(Q6)[b] + (1.0 - fs) * atan2_nb(num, den);
    }
  for (int64_t sw = 0; sw < 4; ++sw) {  // per wrist branch: theta234 and the planar problem of joints 2-4
    const int64_t so = (sw >> 1) * IK_BLOCK, wo = sw * IK_BLOCK;
    const double sg = 1.0 - 2.0 * static_cast<double>(sw & 1);
#pragma GCC ivdep
    for (int64_t b = 0; b < nb; ++b) {
      const int64_t k = so + b;
      const double c1 = R(C1)[k], s1 = R(S1)[k], rr = R(RR)[k], fs = R(SING)[k], t6a = R(T6A)[k];
      const double hs = R(H)[k] + fs;  // never 0 (what it divides is dropped at the singularity)
      const double s5 = sg * (R(H)[k] / rr), c5 = R(C5R)[k] / rr;
      // the second wrist branch negates s5, s6 and c6, its theta6 is the first's +- pi (at the
      // singularity theta6 is the reference for both)
      const double c6 = fs * R(CQ6)[b] + (1.0 - fs) * (sg * R(DEN)[k] / hs);
      const double s6 = fs * R(SQ6)[b] + (1.0 - fs) * (sg * R(NUM)[k] / hs);
      const double flip = (1.0 - fs) * (sg < 0.0 ? 1.0 : 0.0);
      const double t6 = t6a - flip * IK_PI * (2.0 * (t6a > 0.0 ? 1.0 : 0.0) - 1.0);
      const double x0 = R(X0 + 0)[b], x1 = R(X0 + 4)[b], x2 = R(X0 + 8)[b];
      const double y0 = R(X0 + 1)[b], y1 = R(X0 + 5)[b], y2 = R(X0 + 9)[b];
      const double z0 = R(X0 + 2)[b], z1 = R(X0 + 6)[b], z2 = R(X0 + 10)[b];
      const double pp0 = R(W0)[b] + D.d5 * (s6 * x0 + c6 * y0);
      const double pp1 = R(W1)[b] + D.d5 * (s6 * x1 + c6 * y1);
      const double pp2 = R(W2)[b] + D.d5 * (s6 * x2 + c6 * y2);
      const double v0 = c5 * (c6 * x0 - s6 * y0) - s5 * z0;
      const double v1 = c5 * (c6 * x1 - s6 * y1) - s5 * z1;
      const double v2 = c5 * (c6 * x2 - s6 * y2) - s5 * z2;
      const double px = c1 * pp0 + s1 * pp1, py = pp2 - D.d1;
      const double c3 = std::min(std::max((px * px + py * py - D.a2 * D.a2 - D.a3 * D.a3) / (2 * D.a2 * D.a3), -1.0), 1.0);
      const double s3 = std::sqrt((1.0 - c3) * (1.0 + c3));  // both elbow branches: +-theta3, +-s3
      const int64_t q = wo + b;
      R(T5)[q] = sg * R(A5)[k], R(C5)[q] = c5, R(S5)[q] = s5, R(C6)[q] = c6, R(S6)[q] = s6, R(T6)[q] = t6;
      R(T234)[q] = atan2_nb(v2, c1 * v0 + s1 * v1);
      R(C3)[q] = c3, R(S3)[q] = s3;
      R(A3C)[q] = atan2_nb(s3, c3);  // acos(c3)
      R(AIM)[q] = atan2_nb(py, px);
      R(LEAN)[q] = atan2_nb(D.a3 * s3, D.a2 + D.a3 * c3);  // odd in its first argument
    }
  }
  for (int64_t br = 0; br < 8; ++br) {  // per elbow branch: the angles, and FK of them against the pose
    const int64_t so = (br >> 2) * IK_BLOCK, wo = (br >> 1) * IK_BLOCK, oq = 6 * br * IK_BLOCK;
    const double el = 1.0 - 2.0 * static_cast<double>(br & 1);
#pragma GCC ivdep
    for (int64_t b = 0; b < nb; ++b) {
      const int64_t k = so + b, q = wo + b;
      const double c1 = R(C1)[k], s1 = R(S1)[k];
      const double t3 = R(A3C)[q] * el;
      const double t2 = R(AIM)[q] - R(LEAN)[q] * el;
      const double t4 = R(T234)[q] - t2 - t3;
      QS[oq + b] = wrap_angle(R(T1)[k]);
      QS[oq + IK_BLOCK + b] = wrap_angle(t2);
      QS[oq + 2 * IK_BLOCK + b] = wrap_angle(t3);
      QS[oq + 3 * IK_BLOCK + b] = wrap_angle(t4);
      QS[oq + 4 * IK_BLOCK + b] = wrap_angle(R(T5)[q]);
      QS[oq + 5 * IK_BLOCK + b] = wrap_angle(R(T6)[q]);
      // FK: cos and sin of t2 and t4 afresh; of t1, t3, t5, t6 the values they were solved from
      double c2, s2, c4, s4;
      sincos_poly(t2, c2, s2);
      sincos_poly(t4, c4, s4);
      double X[12];
      for (int i = 0; i < 12; ++i) X[i] = R(X0 + i)[b];
      const double hit = ur_reaches(D, c1, s1, c2, s2, R(C3)[q], R(S3)[q] * el, c4, s4, R(C5)[q], R(S5)[q], R(C6)[q],
                                    R(S6)[q], X, tp2, tr2);
      VS[br * IK_BLOCK + b] = hit * R(OK)[b];
    }
  }
}

}  // namespace
}  // namespace fk
