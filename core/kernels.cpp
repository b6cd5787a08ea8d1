// The batch kernels, compiled twice (FK_NS = base: x86-64's SSE2; avx2: AVX2 without FMA) from this
// one source, so that both give the same bits; module.cpp picks one at run time.
#include "kernels.hpp"

#include <cstdlib>
#include <vector>
#if defined(__x86_64__) || defined(_M_X64)
#include <emmintrin.h>
#define FK_HAVE_STREAM 1
#endif

#include "chain_kernel.hpp"
#include "scene_block.hpp"
#include "simd.hpp"
#include "ur_ik_kernel.hpp"

namespace fk {
namespace FK_NS {

namespace {

// Writes a block's poses and Jacobians (column form: row k holds entry k of every configuration)
// in configuration order, past the cache (non-temporal) when asked. Pure data movement: the
// AVX2 path (4x4 transposes in registers) and the scalar one write the same bits.
struct BlockStore {
  double* out;  // (nb, 4, 4) of this block, or null (Jacobians only)
  double* J;    // (nb, 6, dof) or null
  int64_t dof;
  int nt;

  // The next block's q, brought into the cache a slice after each joint of this block: q is read
  // once, from memory, and the first pass over a block (first_nonfinite) had waited on it. A
  // slice a joint saved about 3% of a batch at N = 1e6; the whole 6 KB asked for at the block's
  // start saved nothing measurable.
  const char* next = nullptr;
  int64_t next_bytes = 0;
  int64_t step = 0;  // bytes a joint, a multiple of 64
  void between(int64_t k, int64_t) const {
    const int64_t e = std::min(next_bytes, (k + 1) * step);
    for (int64_t o = k * step; o < e; o += 64) __builtin_prefetch(next + o, 0, 3);
  }

  void operator()(int64_t nb, const double* const* T, const double* Jrows, int64_t rs) const {
    const bool so = nt & 1, sj = (nt & 2) != 0;
    int64_t b = out == nullptr ? nb : 0;
#if defined(FK_HAVE_AVX2)
    const __m256d last = _mm256_set_pd(1.0, 0.0, 0.0, 0.0);
    for (; b + 4 <= nb; b += 4) {
      for (int k0 = 0; k0 < 12; k0 += 4) {
        __m256d c[4];
        transpose4(T[k0] + b, T[k0 + 1] + b, T[k0 + 2] + b, T[k0 + 3] + b, c);
        for (int i = 0; i < 4; ++i) put4(out + 16 * (b + i) + k0, c[i], so);
      }
      for (int i = 0; i < 4; ++i) put4(out + 16 * (b + i) + 12, last, so);
    }
#endif
    for (; b < nb; ++b) {
      alignas(16) double o[16];
      for (int k = 0; k < 12; ++k) o[k] = T[k][b];
      o[12] = o[13] = o[14] = 0.0;
      o[15] = 1.0;
      put(out + 16 * b, o, 16, so);
    }
    if (J == nullptr) return;
    const int64_t nj = 6 * dof;
    b = 0;
#if defined(FK_HAVE_AVX2)
    for (; b + 4 <= nb; b += 4) {
      int64_t r = 0;
      for (; r + 4 <= nj; r += 4) {
        __m256d c[4];
        const double* R = Jrows + r * rs + b;
        transpose4(R, R + rs, R + 2 * rs, R + 3 * rs, c);
        for (int i = 0; i < 4; ++i) put4(J + nj * (b + i) + r, c[i], sj);
      }
      for (; r < nj; r += 2)  // 6 dof is even: the rest is one pair of rows
        for (int i = 0; i < 4; ++i) {
          alignas(16) double two[2] = {Jrows[r * rs + b + i], Jrows[(r + 1) * rs + b + i]};
          put(J + nj * (b + i) + r, two, 2, sj);
        }
    }
#endif
    alignas(16) double local[96];  // one configuration's Jacobian (16 joints), or on the heap
    std::vector<double> heap(b < nb && nj > 96 ? nj : 0);
    double* tmp = nj > 96 ? heap.data() : local;
    for (; b < nb; ++b) {
      for (int64_t r = 0; r < nj; ++r) tmp[r] = Jrows[r * rs + b];
      put(J + nj * b, tmp, nj, sj);
    }
  }

#if defined(FK_HAVE_AVX2)
  static void put4(double* dst, __m256d v, bool stream) {
    if (stream) {  // dst is 16-byte aligned (checked by the caller)
      _mm_stream_pd(dst, _mm256_castpd256_pd128(v));
      _mm_stream_pd(dst + 2, _mm256_extractf128_pd(v, 1));
    } else {
      _mm256_storeu_pd(dst, v);
    }
  }
#endif

  static void put(double* dst, const double* src, int64_t len, bool stream) {
#ifdef FK_HAVE_STREAM
    if (stream) {  // dst is 16-byte aligned (checked by the caller) and len even
      for (int64_t i = 0; i < len; i += 2) _mm_stream_pd(dst + i, _mm_loadu_pd(src + i));
      return;
    }
#endif
    for (int64_t i = 0; i < len; ++i) dst[i] = src[i];
  }
};

double* aligned_scratch(int64_t doubles) {
  void* p = std::aligned_alloc(64, ((doubles * 8 + 63) / 64) * 64);
  return static_cast<double*>(p);
}

}  // namespace

int64_t chain_blocks(const double* q, int64_t n, int64_t dof, const double* P, double* out, double* J, int nt) {
  const bool want_j = J != nullptr;
  double* S = aligned_scratch(chain_work_rows(dof, want_j) * ROW);
  const int64_t m = static_cast<int64_t>(P[0]);  // joints: the prefetch's slices
  int64_t bad = -1;
  for (int64_t n0 = 0; n0 < n; n0 += BLOCK) {
    const int64_t nb = std::min(BLOCK, n - n0);
    const double* qb = q + n0 * dof;
    const int64_t f = first_nonfinite<0>(qb, nb, dof);
    if (f >= 0) {
      bad = n0 + f;
      break;
    }
    BlockStore store{out ? out + 16 * n0 : nullptr, want_j ? J + 6 * dof * n0 : nullptr, dof, nt};
    if (n0 + BLOCK < n && m > 0) {
      store.next = reinterpret_cast<const char*>(qb + BLOCK * dof);
      store.next_bytes = std::min(BLOCK, n - n0 - BLOCK) * dof * 8;
      store.step = (store.next_bytes / m + 64) & ~int64_t(63);
    }
    if (want_j)
      chain_block<0, true>(qb, nb, dof, P, S, store);
    else
      chain_block<0, false>(qb, nb, dof, P, S, store);
  }
#ifdef FK_HAVE_STREAM
  if (nt) _mm_sfence();  // non-temporal stores are weakly ordered
#endif
  std::free(S);
  return bad;
}

bool chain_one(const double* q, int64_t dof, const double* P, double* T, double* J) {
  if (first_nonfinite<1>(q, 1, dof) >= 0) return false;
  const int64_t rows = chain_work_rows(dof, J != nullptr);
  double local[R_J + 6 * 16];
  std::vector<double> big;
  double* S = local;
  if (rows > R_J + 6 * 16) {
    big.resize(rows);
    S = big.data();
  }
  BlockStore store{T, J, dof, 0};
  if (J != nullptr)
    chain_block<1, true>(q, 1, dof, P, S, store);
  else
    chain_block<1, false>(q, 1, dof, P, S, store);
  return true;
}

void sincos_array(const double* v, int64_t n, double* c, double* s) { sincos_block(v, n, c, s); }

void sincos_precise_array(const double* v, int64_t n, double* c, double* s) {
  for (int64_t i = 0; i < n; ++i) sincos_any(v[i], c[i], s[i]);
}

void atan2_array(const double* y, const double* x, int64_t n, double* out) {
  for (int64_t i = 0; i < n; ++i) out[i] = atan2_nb(y[i], x[i]);
}

int64_t scene_work_doubles(const SceneChains& s, int64_t dof) {
  return (chain_work_rows(dof, false) + (s.nf + 1) * POSE_ROWS) * ROW + dof * BLOCK;
}

int64_t scene_soa_doubles(int64_t g) { return g * POSE_ROWS * ROW; }

// The shapes' world poses of nb <= BLOCK configurations q (nb, dof), finite (the caller checked
// them): in column form into soa (scene_soa_doubles(g)) and, when out is not null, as rows into
// out (nb, g, 16); work holds scene_work_doubles(s, dof) doubles.
void scene_poses_block(const SceneChains& s, const double* q, int64_t nb, int64_t dof, double* work, double* soa,
                       double* out) {
  double* S = work;
  double* L = S + chain_work_rows(dof, false) * ROW;  // the link rows' poses, POSE_ROWS rows each
  double* tmp = L + s.nf * POSE_ROWS * ROW;
  double* qpart = tmp + POSE_ROWS * ROW;
  int64_t have = -1;  // the first column of q held in qpart
  for (int64_t f = 0; f < s.nf; ++f) {
    const int64_t first = s.chain_q[2 * f], count = s.chain_q[2 * f + 1];
    const double* src = count != dof ? qpart : q;  // one robot of several: its columns, contiguous
    if (count != dof && have != first) {
      for (int64_t b = 0; b < nb; ++b) std::copy(q + b * dof + first, q + b * dof + first + count, qpart + b * count);
      have = first;
    }
    double* Lf = L + f * POSE_ROWS * ROW;
    const int64_t up = s.frame_parent[f];
    chain_block<0, false>(src, nb, count, s.P + s.off[f], S, ColumnStore{up < 0 ? Lf : tmp});
    if (up >= 0) mul_rigid_cols(L + up * POSE_ROWS * ROW, tmp, Lf, nb);
  }
  for (int64_t i = 0; i < s.g; ++i) {
    double* shape = soa + i * POSE_ROWS * ROW;
    const double* R = s.right + 16 * i;
    const int64_t f = s.frame_of[i];
    if (f < 0) {
      for (int k = 0; k < POSE_ROWS; ++k) std::fill(shape + k * ROW, shape + k * ROW + nb, R[k]);
    } else if (is_identity_pose(s.left + 16 * i)) {
      mul_rigid_cols_const(L + f * POSE_ROWS * ROW, R, shape, nb);
    } else {
      mul_const_rigid_cols(s.left + 16 * i, L + f * POSE_ROWS * ROW, tmp, nb);
      mul_rigid_cols_const(tmp, R, shape, nb);
    }
    if (out == nullptr) continue;
    const int64_t stride = 16 * s.g;
    double* o = out + 16 * i;
    for (int64_t b = 0; b < nb; ++b) {
      double* ob = o + b * stride;
      for (int k = 0; k < POSE_ROWS; ++k) ob[k] = shape[k * ROW + b];
      ob[12] = ob[13] = ob[14] = 0.0;
      ob[15] = 1.0;
    }
  }
}

void sphere_bounds_within(const double* soa, int64_t nb, const int64_t* pairs, int64_t np, const int64_t* kinds,
                          const double* bound, double margin, double* near) {
  sphere_bounds_lanes(soa, nb, pairs, np, kinds, bound, margin, near);
}

int64_t pose_row_stride() { return ROW; }

void capsule_pairs_within(const double* soa, int64_t nb, const int64_t* pairs, int64_t np, const double* params,
                          const double* bound, double margin, double* acc) {
  capsule_pairs_lanes(soa, nb, pairs, np, params, bound, margin, acc);
}

}  // namespace FK_NS
}  // namespace fk

namespace fk {
namespace FK_NS {

// ur_ik_block over the poses T (n, 4, 4): the invalid branches of a pose with a valid one read 0;
// a pose with none keeps all eight as they came out (the caller's rescue starts from them).
void ur_ik_serial(const double* rows, const double* T, const double* q6_ref, int64_t n, double tol, double* Q,
                  bool* V) {
  const UrDims D{rows[0], rows[12], rows[16], rows[20], rows[5], rows[9]};  // rows (6, 4): d, a, alpha, theta
  const double tp2 = tol * tol;
  const double tr2 = tol < IK_PI ? 8.0 * std::sin(0.5 * tol) * std::sin(0.5 * tol) : 8.0;  // any rotation is within pi
  // this thread's scratch, allocated once (zeroing 90 KiB per call was most of a one-pose call)
  thread_local std::vector<double> S(IK_ROWS * IK_LANES), QS(48 * IK_BLOCK), VS(8 * IK_BLOCK);
  thread_local std::vector<uint64_t> keep(8 * IK_BLOCK);
  for (int64_t n0 = 0; n0 < n; n0 += IK_BLOCK) {
    const int64_t nb = std::min(IK_BLOCK, n - n0);
    ur_ik_block(D, T + 16 * n0, q6_ref + n0, nb, tp2, tr2, S.data(), QS.data(), VS.data());
    // a branch's angles are kept where it is valid, or where no branch of its pose is (the
    // caller's rescue starts from them); others read 0 (a mask of bits: +0.0, exactly)
#pragma GCC ivdep
    for (int64_t b = 0; b < nb; ++b) {
      double some = 0.0;
      for (int br = 0; br < 8; ++br) some = std::max(some, VS[br * IK_BLOCK + b]);
      for (int br = 0; br < 8; ++br) {
        const bool valid = VS[br * IK_BLOCK + b] > 0.5;
        keep[br * IK_BLOCK + b] = (valid || some < 0.5) ? ~uint64_t{0} : 0;
      }
    }
    for (int br = 0; br < 8; ++br)
      for (int j = 0; j < 6; ++j) {
        double* row = QS.data() + (6 * br + j) * IK_BLOCK;
        const uint64_t* m = keep.data() + br * IK_BLOCK;
#pragma GCC ivdep
        for (int64_t b = 0; b < nb; ++b) row[b] = double_of(bits_of(row[b]) & m[b]);
      }
    for (int64_t b = 0; b < nb; ++b)
      for (int br = 0; br < 8; ++br) V[8 * (n0 + b) + br] = VS[br * IK_BLOCK + b] > 0.5;
    int64_t b = 0;
#if defined(FK_HAVE_AVX2)
    for (; b + 4 <= nb; b += 4)  // rows (6 branch + joint) x poses -> poses x 48, by 4x4 transposes
      for (int k = 0; k < 48; k += 4) {
        __m256d c[4];
        const double* R = QS.data() + k * IK_BLOCK + b;
        transpose4(R, R + IK_BLOCK, R + 2 * IK_BLOCK, R + 3 * IK_BLOCK, c);
        for (int i = 0; i < 4; ++i) _mm256_storeu_pd(Q + 48 * (n0 + b + i) + k, c[i]);
      }
#endif
    for (; b < nb; ++b)
      for (int k = 0; k < 48; ++k) Q[48 * (n0 + b) + k] = QS[k * IK_BLOCK + b];
  }
}

}  // namespace FK_NS
}  // namespace fk
