// World poses of a scene's shapes for a block of configurations, in column form: row k of a pose
// is one array with a value per configuration, so every product below is a loop over the block
// that the compiler turns into SIMD lanes. The arithmetic is that of collision.cpp's world_poses
// (mul_rigid's order of terms, the identity mount skipped), lane by lane, so both give the same
// bits; only the layout differs.
#pragma once
#include <algorithm>
#include <cstdint>

#include "chain_kernel.hpp"
#include "collision.hpp"
#include "kernels.hpp"
#include "rigid.hpp"

namespace fk {
namespace {

constexpr int64_t POSE_ROWS = 12;  // the top three rows of a rigid 4x4

// C = A B (rigid, column form, nb lanes; rows of stride ROW). A's rows may be B's (not C's).
inline void mul_rigid_cols(const double* A, const double* B, double* C, int64_t nb) {
  for (int i = 0; i < 3; ++i) {
    const double *a0 = A + (4 * i) * ROW, *a1 = A + (4 * i + 1) * ROW, *a2 = A + (4 * i + 2) * ROW;
    for (int j = 0; j < 4; ++j) {
      const double *b0 = B + j * ROW, *b1 = B + (4 + j) * ROW, *b2 = B + (8 + j) * ROW;
      double* c = C + (4 * i + j) * ROW;
#pragma GCC ivdep
      for (int64_t b = 0; b < nb; ++b) c[b] = a0[b] * b0[b] + a1[b] * b1[b] + a2[b] * b2[b];
    }
    const double* a3 = A + (4 * i + 3) * ROW;
    double* c3 = C + (4 * i + 3) * ROW;
#pragma GCC ivdep
    for (int64_t b = 0; b < nb; ++b) c3[b] = c3[b] + a3[b];
  }
}

// C = A R with R a constant rigid 4x4 (row-major), A in column form.
inline void mul_rigid_cols_const(const double* A, const double* R, double* C, int64_t nb) {
  for (int i = 0; i < 3; ++i) {
    const double *a0 = A + (4 * i) * ROW, *a1 = A + (4 * i + 1) * ROW, *a2 = A + (4 * i + 2) * ROW;
    const double* a3 = A + (4 * i + 3) * ROW;
    for (int j = 0; j < 4; ++j) {
      const double r0 = R[j], r1 = R[4 + j], r2 = R[8 + j];
      double* c = C + (4 * i + j) * ROW;
      if (j < 3) {
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) c[b] = a0[b] * r0 + a1[b] * r1 + a2[b] * r2;
      } else {
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) c[b] = (a0[b] * r0 + a1[b] * r1 + a2[b] * r2) + a3[b];
      }
    }
  }
}

// C = L A with L a constant rigid 4x4 (row-major), A in column form.
inline void mul_const_rigid_cols(const double* L, const double* A, double* C, int64_t nb) {
  for (int i = 0; i < 3; ++i) {
    const double l0 = L[4 * i], l1 = L[4 * i + 1], l2 = L[4 * i + 2], l3 = L[4 * i + 3];
    for (int j = 0; j < 4; ++j) {
      const double *b0 = A + j * ROW, *b1 = A + (4 + j) * ROW, *b2 = A + (8 + j) * ROW;
      double* c = C + (4 * i + j) * ROW;
      if (j < 3) {
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) c[b] = l0 * b0[b] + l1 * b1[b] + l2 * b2[b];
      } else {
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) c[b] = (l0 * b0[b] + l1 * b1[b] + l2 * b2[b]) + l3;
      }
    }
  }
}

// std::clamp(x, 0, 1)'s two selects (std::max(x, 0) is x < 0 ? 0 : x, std::min(y, 1) is 1 < y ? 1 : y)
inline double clamp01(double x) { return std::min(std::max(x, 0.0), 1.0); }

// acc[b] = 1 where some pair (ia, ib) of the np in pairs, both capsules (a sphere: one of no
// length), is within margin in lane b; other lanes keep their value. Shape i's pose is rows
// SH + 12 i ROW of column form. The arithmetic is collision.cpp's lower_bound, capsule_parts,
// segment_segment and pair_within, term for term, with selects for its branches (a division by
// zero in a lane whose branch is not taken is computed and dropped), so a lane decides as the
// one-configuration code does.
inline void capsule_pairs_lanes(const double* SH, int64_t nb, const int64_t* pairs, int64_t np, const double* params,
                                const double* bound, double margin, double* acc) {
  constexpr double TINY = 1e-12;
  for (int64_t k = 0; k < np; ++k) {
    const int64_t ia = pairs[2 * k], ib = pairs[2 * k + 1];
    const double* A = SH + ia * POSE_ROWS * ROW;
    const double* B = SH + ib * POSE_ROWS * ROW;
    const double ha = params[3 * ia + 1], hb = params[3 * ib + 1], la = 2.0 * ha, lb = 2.0 * hb;
    const double ba = bound[ia], bb = bound[ib];
    const double reach = params[3 * ia] + params[3 * ib] + margin;
    const double reach2 = reach * reach;
    if (!(reach >= 0.0)) continue;  // no lane can be within
#pragma GCC ivdep
    for (int64_t b = 0; b < nb; ++b) {
      const double zax = A[2 * ROW + b], zay = A[6 * ROW + b], zaz = A[10 * ROW + b];
      const double cax = A[3 * ROW + b], cay = A[7 * ROW + b], caz = A[11 * ROW + b];
      const double zbx = B[2 * ROW + b], zby = B[6 * ROW + b], zbz = B[10 * ROW + b];
      const double cbx = B[3 * ROW + b], cby = B[7 * ROW + b], cbz = B[11 * ROW + b];
      const double gx = cbx - cax, gy = cby - cay, gz = cbz - caz;
      const double lower = std::sqrt(gx * gx + gy * gy + gz * gz) - ba - bb;
      const double p1x = cax - ha * zax, p1y = cay - ha * zay, p1z = caz - ha * zaz;
      const double d1x = la * zax, d1y = la * zay, d1z = la * zaz;
      const double p2x = cbx - hb * zbx, p2y = cby - hb * zby, p2z = cbz - hb * zbz;
      const double d2x = lb * zbx, d2y = lb * zby, d2z = lb * zbz;
      const double rx = p1x - p2x, ry = p1y - p2y, rz = p1z - p2z;
      const double a = d1x * d1x + d1y * d1y + d1z * d1z, e = d2x * d2x + d2y * d2y + d2z * d2z;
      const double f = d2x * rx + d2y * ry + d2z * rz, c = d1x * rx + d1y * ry + d1z * rz;
      const double bd = d1x * d2x + d1y * d2y + d1z * d2z;
      const double denom = a * e - bd * bd;
      // every branch's value, then selects (no control flow: the loop vectorizes)
      const double sgen = clamp01((bd * f - c * e) / denom);
      const double sg = denom > TINY * a * e ? sgen : 0.0;
      const double tg = (bd * sg + f) / e;
      const double tc = clamp01(tg);
      const double s2 = clamp01((bd * tc - c) / a);
      const double sg2 = ((tg < 0.0) | (tg > 1.0)) ? s2 : sg;
      const double sa = clamp01(-c / a), tf = clamp01(f / e);
      const bool a0 = a <= TINY, e0 = e <= TINY;
      const double s = a0 ? 0.0 : (e0 ? sa : sg2);
      const double t = a0 ? (e0 ? 0.0 : tf) : (e0 ? 0.0 : tc);
      const double qx = (p2x + t * d2x) - (p1x + s * d1x), qy = (p2y + t * d2y) - (p1y + s * d1y),
                   qz = (p2z + t * d2z) - (p1z + s * d1z);
      const bool within = (lower <= margin) & (qx * qx + qy * qy + qz * qz <= reach2);
      acc[b] = within ? 1.0 : acc[b];
    }
  }
}

// near[k ROW + b] = 1 where pair k's bounding spheres are within margin in lane b (a half-space:
// the other shape's centre height less its radius), else 0: collision.cpp's lower_bound, term
// for term, so a lane skips exactly the pairs the one-configuration code skips.
inline void sphere_bounds_lanes(const double* SH, int64_t nb, const int64_t* pairs, int64_t np, const int64_t* kinds,
                                const double* bound, double margin, double* near) {
  for (int64_t k = 0; k < np; ++k) {
    int64_t ia = pairs[2 * k], ib = pairs[2 * k + 1];
    if (kinds[ib] == collision::HALFSPACE) std::swap(ia, ib);
    const double* A = SH + ia * POSE_ROWS * ROW;
    const double* B = SH + ib * POSE_ROWS * ROW;
    double* out = near + k * ROW;
    if (kinds[ia] == collision::HALFSPACE) {
      const double bb = bound[ib];
#pragma GCC ivdep
      for (int64_t b = 0; b < nb; ++b) {
        const double gx = B[3 * ROW + b] - A[3 * ROW + b], gy = B[7 * ROW + b] - A[7 * ROW + b],
                     gz = B[11 * ROW + b] - A[11 * ROW + b];
        const double lower = (gx * A[2 * ROW + b] + gy * A[6 * ROW + b] + gz * A[10 * ROW + b]) - bb;
        out[b] = lower <= margin ? 1.0 : 0.0;
      }
    } else {
      const double ba = bound[ia], bb = bound[ib];
#pragma GCC ivdep
      for (int64_t b = 0; b < nb; ++b) {
        const double gx = B[3 * ROW + b] - A[3 * ROW + b], gy = B[7 * ROW + b] - A[7 * ROW + b],
                     gz = B[11 * ROW + b] - A[11 * ROW + b];
        const double lower = std::sqrt(gx * gx + gy * gy + gz * gz) - ba - bb;
        out[b] = lower <= margin ? 1.0 : 0.0;
      }
    }
  }
}

// The chain kernel's result into column form (rows of stride ROW).
struct ColumnStore {
  double* E;
  void between(int64_t, int64_t) const {}
  void operator()(int64_t nb, const double* const* T, const double*, int64_t) const {
    for (int k = 0; k < POSE_ROWS; ++k) std::copy(T[k], T[k] + nb, E + k * ROW);
  }
};

}  // namespace
}  // namespace fk
