// The chain kernel: poses (and geometric Jacobians) of a packed chain C0 Z1(v1) C1 ... Zm(vm) Cm
// (see kinematics/chain.py, Chain.packed) for a block of configurations held in column form.
//
// Row r of a column of the running pose is one row of the scratch with a value per configuration
// of the block, so every update is a loop over configurations (SIMD lanes). Columns 0-2 live in
// slots (cols[j]) with signs (g[j]): the pose's column j is g[j] times its slot. A constant whose
// rotation is a signed permutation (DH alphas of 0 or +-90 degrees, URDF rpy of quarter turns)
// renames slots and flips signs, exactly, with no arithmetic. Multiplying by +-1 commutes with
// rounding, so the same formula with one configuration (W = 1) gives the same bits as any lane of
// a block: the single-configuration path and the batch path are this one code. The rows of the
// scratch never overlap, so the loops over a block carry no dependence (GCC ivdep: otherwise it
// versions them on run-time overlap checks, and with more than a few rows keeps them scalar).
#pragma once
#include <algorithm>
#include <cstdint>
#include <type_traits>

#include "fmath.hpp"

namespace fk {
// Internal linkage: kernels.cpp is compiled once per instruction set, and each copy must keep its
// own code (as inline functions the linker would keep one for both).
namespace {

constexpr int64_t PACK_HEAD = 14;  // m, dof, C0's top 3x4 (row-major)
constexpr int64_t PACK_REC = 23;   // per joint: see Chain.packed
constexpr int64_t BLOCK = 128;     // configurations per block: its rows stay in L1
constexpr int64_t ROW = BLOCK + 8;  // rows four apart are not 4 KiB apart (4K aliasing)
constexpr int64_t SLOTS = 7;        // six slots for columns 0-2 (double-buffered), slot 6 is column 3
constexpr int64_t R_COS = 3 * SLOTS, R_SIN = R_COS + 1, R_V = R_COS + 2, R_J = R_COS + 3;

inline int64_t chain_work_rows(int64_t dof, bool jacobian) { return R_J + (jacobian ? 6 * dof : 0); }

// The first configuration of q (nb rows of dof values) holding NaN or infinity, or -1.
template <int W>
inline int64_t first_nonfinite(const double* q, int64_t nb_dyn, int64_t dof) {
  const int64_t nb = W > 0 ? W : nb_dyn;
  // the largest |q|'s bits, one vector loop: |q|'s bits are below 2^63, so a signed maximum is
  // the unsigned one, and AVX2 has a signed 64-bit compare (an unsigned one costs two more
  // operations an element)
  int64_t worst = 0;
  for (int64_t i = 0; i < nb * dof; ++i) worst = std::max(worst, static_cast<int64_t>(bits_of(q[i]) & ABS_MASK));
  if (static_cast<uint64_t>(worst) < INF_BITS) return -1;
  for (int64_t i = 0; i < nb * dof; ++i)
    if ((bits_of(q[i]) & ABS_MASK) >= INF_BITS) return i / dof;
  return -1;
}

// Poses out (nb, 4, 4) and, when WANT_J, Jacobians J (nb, 6, dof) of the configurations q
// (nb, dof), with scratch S of chain_work_rows(dof, WANT_J) rows of stride RS (1 when W = 1).
// q is assumed finite (first_nonfinite is the caller's). Store writes the outputs.
template <int W, bool WANT_J, class Store>
inline void chain_block(const double* q, int64_t nb_dyn, int64_t dof, const double* P, double* S,
                        Store store) {
  constexpr int64_t RS = W == 1 ? 1 : ROW;
  const int64_t nb = W > 0 ? W : nb_dyn;
  auto row = [&](int64_t r) { return S + r * RS; };
  auto slot = [&](int64_t s, int64_t r) { return S + (3 * s + r) * RS; };
  int cols[3] = {0, 1, 2};
  double g[3] = {1.0, 1.0, 1.0};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      double* d = slot(c < 3 ? c : 6, r);
      const double v = P[2 + 4 * r + c];
#pragma GCC ivdep
      for (int64_t b = 0; b < nb; ++b) d[b] = v;
    }
  if (WANT_J)
    for (int64_t r = 0; r < 6 * dof; ++r) {
      double* d = row(R_J + r);
#pragma GCC ivdep
      for (int64_t b = 0; b < nb; ++b) d[b] = 0.0;
    }
  const int64_t m = static_cast<int64_t>(P[0]);
  double* cs = row(R_COS);
  double* sn = row(R_SIN);
  double* v = row(R_V);
  for (int64_t k = 0; k < m; ++k) {
    const double* rec = P + PACK_HEAD + PACK_REC * k;
    const bool revolute = rec[0] > 0.5;
    const int64_t idx = static_cast<int64_t>(rec[1]);
    const double mult = rec[2], off = rec[3];
#pragma GCC ivdep
    for (int64_t b = 0; b < nb; ++b) v[b] = q[b * dof + idx] * mult + off;
    if (WANT_J) {  // this joint's columns, from its axis z (column 2) and origin o (column 3)
      const double mg = mult * g[2];
      const double* z[3] = {slot(cols[2], 0), slot(cols[2], 1), slot(cols[2], 2)};
      const double* o[3] = {slot(6, 0), slot(6, 1), slot(6, 2)};
      for (int a = 0; a < 3; ++a) {
        double* lin = row(R_J + a * dof + idx);
        const double* za = z[a];
        if (revolute) {
          const int u = (a + 1) % 3, x = (a + 2) % 3;
          const double *zu = z[u], *zx = z[x], *ou = o[u], *ox = o[x];
          double* ang = row(R_J + (3 + a) * dof + idx);
#pragma GCC ivdep
          for (int64_t b = 0; b < nb; ++b) {
            ang[b] = ang[b] + mg * za[b];
            lin[b] = lin[b] - mg * (zu[b] * ox[b] - zx[b] * ou[b]);
          }
        } else {
#pragma GCC ivdep
          for (int64_t b = 0; b < nb; ++b) lin[b] = lin[b] + mg * za[b];
        }
      }
    }
    // T <- T C's translation, from the columns after the joint's motion: terms with a zero
    // translation entry are left out (DH constants have one or two): x*0 is +-0, which adds
    // nothing to a finite sum but the sign of a zero, so the values are those of all three terms.
    // (The joint moves neither the signs g nor the slots, so the terms are known before it.)
    int nz = 0, which[3];
    double tz[3];
    for (int j = 0; j < 3; ++j)
      if (rec[11 + j] != 0.0) which[nz] = j, tz[nz++] = rec[11 + j] * g[j];
    double *O0 = slot(6, 0), *O1 = slot(6, 1), *O2 = slot(6, 2);
    bool moved = false;  // the translation done in the rotation's loop
    if (revolute) {
      const double h = g[0] * g[1];  // +-1: the sine carries the two slots' signs (exact)
      // T <- T Rz(v) on the two slots of columns 0 and 1, the three rows in one loop (the cosine
      // and sine read once; they come from their own pass: the rare lanes sincos_fast cannot
      // take are mended there before the rotation), and with one or two translation terms, the
      // translation in the same loop from the new columns still in registers
      double *X0 = slot(cols[0], 0), *X1 = slot(cols[0], 1), *X2 = slot(cols[0], 2);
      double *Y0 = slot(cols[1], 0), *Y1 = slot(cols[1], 1), *Y2 = slot(cols[1], 2);
      const double *Z0 = slot(cols[2], 0), *Z1 = slot(cols[2], 1), *Z2 = slot(cols[2], 2);
      sincos_block(v, nb, cs, sn);
      auto rotate = [&](auto nzc, auto wa, auto wb) {
        constexpr int NZ = decltype(nzc)::value, WA = decltype(wa)::value, WB = decltype(wb)::value;
        const double ta = NZ > 0 ? tz[0] : 0.0, tb = NZ > 1 ? tz[1] : 0.0;
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) {
          const double c = cs[b], sv = sn[b] * h;
          const double x0 = X0[b], y0 = Y0[b], x1 = X1[b], y1 = Y1[b], x2 = X2[b], y2 = Y2[b];
          const double nx0 = x0 * c + y0 * sv, ny0 = y0 * c - x0 * sv;
          const double nx1 = x1 * c + y1 * sv, ny1 = y1 * c - x1 * sv;
          const double nx2 = x2 * c + y2 * sv, ny2 = y2 * c - x2 * sv;
          X0[b] = nx0, Y0[b] = ny0, X1[b] = nx1, Y1[b] = ny1, X2[b] = nx2, Y2[b] = ny2;
          if constexpr (NZ > 0) {
            auto pick = [&](auto w, double nx, double ny, const double* Z) {
              constexpr int WC = decltype(w)::value;
              if constexpr (WC == 0) return nx;
              else if constexpr (WC == 1) return ny;
              else return Z[b];
            };
            const double a0 = pick(wa, nx0, ny0, Z0), a1 = pick(wa, nx1, ny1, Z1), a2 = pick(wa, nx2, ny2, Z2);
            if constexpr (NZ == 1) {
              O0[b] = O0[b] + a0 * ta;
              O1[b] = O1[b] + a1 * ta;
              O2[b] = O2[b] + a2 * ta;
            } else {
              const double b0 = pick(wb, nx0, ny0, Z0), b1 = pick(wb, nx1, ny1, Z1), b2 = pick(wb, nx2, ny2, Z2);
              O0[b] = O0[b] + (a0 * ta + b0 * tb);
              O1[b] = O1[b] + (a1 * ta + b1 * tb);
              O2[b] = O2[b] + (a2 * ta + b2 * tb);
            }
          }
        }
      };
      using I0 = std::integral_constant<int, 0>;
      using I1 = std::integral_constant<int, 1>;
      using I2 = std::integral_constant<int, 2>;
      moved = nz < 3;
      if (nz == 0 || nz == 3) rotate(I0{}, I0{}, I0{});  // three terms: the translation's own loop below
      else if (nz == 1 && which[0] == 0) rotate(I1{}, I0{}, I0{});
      else if (nz == 1 && which[0] == 1) rotate(I1{}, I1{}, I0{});
      else if (nz == 1) rotate(I1{}, I2{}, I0{});
      else if (nz == 2 && which[0] == 0 && which[1] == 1) rotate(I2{}, I0{}, I1{});
      else if (nz == 2 && which[0] == 0) rotate(I2{}, I0{}, I2{});
      else rotate(I2{}, I1{}, I2{});
    } else {
#pragma GCC ivdep
      for (int64_t b = 0; b < nb; ++b) v[b] = v[b] * g[2];
      for (int r = 0; r < 3; ++r) {  // T <- T Tz(v)
        const double* Z = slot(cols[2], r);
        double* O = slot(6, r);
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) O[b] = O[b] + Z[b] * v[b];
      }
    }
    if (!moved) {  // a prismatic joint, or three terms
      if (nz == 1) {
        const double *A0 = slot(cols[which[0]], 0), *A1 = slot(cols[which[0]], 1), *A2 = slot(cols[which[0]], 2);
        const double ta = tz[0];
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) {
          O0[b] = O0[b] + A0[b] * ta;
          O1[b] = O1[b] + A1[b] * ta;
          O2[b] = O2[b] + A2[b] * ta;
        }
      } else if (nz == 2) {
        const double *A0 = slot(cols[which[0]], 0), *A1 = slot(cols[which[0]], 1), *A2 = slot(cols[which[0]], 2);
        const double *B0 = slot(cols[which[1]], 0), *B1 = slot(cols[which[1]], 1), *B2 = slot(cols[which[1]], 2);
        const double ta = tz[0], tb = tz[1];
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) {
          O0[b] = O0[b] + (A0[b] * ta + B0[b] * tb);
          O1[b] = O1[b] + (A1[b] * ta + B1[b] * tb);
          O2[b] = O2[b] + (A2[b] * ta + B2[b] * tb);
        }
      } else if (nz == 3) {
        for (int r = 0; r < 3; ++r) {
          double* O = slot(6, r);
          const double* A = slot(cols[0], r);
          const double* B = slot(cols[1], r);
          const double* C = slot(cols[2], r);
          const double ta = tz[0], tb = tz[1], tc = tz[2];
#pragma GCC ivdep
          for (int64_t b = 0; b < nb; ++b) O[b] = O[b] + ((A[b] * ta + B[b] * tb) + C[b] * tc);
        }
      }
    }
    if (rec[4] > 0.5) {  // a signed permutation: column j of R is sigma_j e_{p_j}
      int nc[3];
      double ng[3];
      for (int j = 0; j < 3; ++j) {
        const int p = static_cast<int>(rec[5 + j]);
        nc[j] = cols[p];
        ng[j] = rec[8 + j] * g[p];
      }
      for (int j = 0; j < 3; ++j) cols[j] = nc[j], g[j] = ng[j];
    } else {  // any rotation: the new columns in free slots, from the old columns R's zeros leave in
      // (a zero entry's term is +-0, which changes no finite sum but a zero's sign); a column of
      // R that is +-e_p renames column p, exactly (Rz(phi) after a z joint: the hand of a Panda)
      int freed[3], nf = 0;
      for (int s = 0; s < 6 && nf < 3; ++s)
        if (s != cols[0] && s != cols[1] && s != cols[2]) freed[nf++] = s;
      const double* R = rec + 14;
      int nc[3];
      double ng[3];
      for (int j = 0; j < 3; ++j) {
        int from[3], nt = 0;  // the old columns with a term
        double coef[3];
        for (int i = 0; i < 3; ++i)
          if (R[3 * i + j] != 0.0) from[nt] = i, coef[nt++] = R[3 * i + j] * g[i];
        if (nt == 1 && std::fabs(R[3 * from[0] + j]) == 1.0) {
          nc[j] = cols[from[0]], ng[j] = coef[0];
          continue;
        }
        nc[j] = freed[j], ng[j] = 1.0;
        for (int r = 0; r < 3; ++r) {
          const double* A = slot(cols[from[0]], r);
          const double* B = slot(cols[from[nt > 1 ? 1 : 0]], r);
          const double* C = slot(cols[from[nt > 2 ? 2 : 0]], r);
          const double a = coef[0], bc = nt > 1 ? coef[1] : 0.0, cc = nt > 2 ? coef[2] : 0.0;
          double* N = slot(freed[j], r);
          if (nt == 1) {
#pragma GCC ivdep
            for (int64_t b = 0; b < nb; ++b) N[b] = A[b] * a;
          } else if (nt == 2) {
#pragma GCC ivdep
            for (int64_t b = 0; b < nb; ++b) N[b] = A[b] * a + B[b] * bc;
          } else {
#pragma GCC ivdep
            for (int64_t b = 0; b < nb; ++b) N[b] = (A[b] * a + B[b] * bc) + C[b] * cc;
          }
        }
      }
      for (int j = 0; j < 3; ++j) cols[j] = nc[j], g[j] = ng[j];
    }
    store.between(k, m);  // the store's hook between joints (BlockStore: the next block's prefetch)
  }
  for (int j = 0; j < 3; ++j) {  // the signs into the slots: the pose's columns as they are
    if (g[j] == 1.0) continue;
    for (int r = 0; r < 3; ++r) {
      double* X = slot(cols[j], r);
#pragma GCC ivdep
      for (int64_t b = 0; b < nb; ++b) X[b] = X[b] * g[j];
    }
  }
  if (WANT_J)  // every linear column gains w x p (p the end's origin)
    for (int64_t d = 0; d < dof; ++d)
      for (int a = 0; a < 3; ++a) {
        const int u = (a + 1) % 3, x = (a + 2) % 3;
        double* lin = row(R_J + a * dof + d);
        const double* wu = row(R_J + (3 + u) * dof + d);
        const double* wx = row(R_J + (3 + x) * dof + d);
        const double* pu = slot(6, u);
        const double* px = slot(6, x);
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) lin[b] = lin[b] + (wu[b] * px[b] - wx[b] * pu[b]);
      }
  const double* T[12];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T[4 * r + c] = slot(c < 3 ? cols[c] : 6, r);
  store(nb, T, row(R_J), RS);
}

}  // namespace
}  // namespace fk
