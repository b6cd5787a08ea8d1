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
#include "ur_ik_kernel.hpp"

namespace fk {
namespace FK_NS {

namespace {

// Writes a block's poses and Jacobians, past the cache (non-temporal) when asked.
struct BlockStore {
  double* out;  // (nb, 4, 4) of this block
  double* J;    // (nb, 6, dof) or null
  int64_t dof;
  int nt;
  void operator()(int64_t nb, const double* const* T, const double* Jrows, int64_t rs) const {
    for (int64_t b = 0; b < nb; ++b) {
      alignas(16) double o[16];
      for (int k = 0; k < 12; ++k) o[k] = T[k][b];
      o[12] = o[13] = o[14] = 0.0;
      o[15] = 1.0;
      put(out + 16 * b, o, 16, nt & 1);
    }
    if (J == nullptr) return;
    const int64_t nj = 6 * dof;
    std::vector<double> tmp;  // one configuration's Jacobian
    alignas(16) double small[64];
    double* o = small;
    if (nj > 64) {
      tmp.resize(nj);
      o = tmp.data();
    }
    for (int64_t b = 0; b < nb; ++b) {
      for (int64_t r = 0; r < nj; ++r) o[r] = Jrows[r * rs + b];
      put(J + nj * b, o, nj, (nt & 2) && nj <= 64);
    }
  }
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
  int64_t bad = -1;
  for (int64_t n0 = 0; n0 < n; n0 += BLOCK) {
    const int64_t nb = std::min(BLOCK, n - n0);
    const double* qb = q + n0 * dof;
    const int64_t f = first_nonfinite<0>(qb, nb, dof);
    if (f >= 0) {
      bad = n0 + f;
      break;
    }
    BlockStore store{out + 16 * n0, want_j ? J + 6 * dof * n0 : nullptr, dof, nt};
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

void sincos_array(const double* v, int64_t n, double* c, double* s) {
  for (int64_t i = 0; i < n; ++i) sincos_poly(v[i], c[i], s[i]);
  for (int64_t i = 0; i < n; ++i)
    if (!(std::fabs(v[i]) < SINCOS_BIG)) c[i] = std::cos(v[i]), s[i] = std::sin(v[i]);
}

void atan2_array(const double* y, const double* x, int64_t n, double* out) {
  for (int64_t i = 0; i < n; ++i) out[i] = atan2_nb(y[i], x[i]);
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
  std::vector<double> S(IK_ROWS * IK_LANES), QS(48 * IK_BLOCK), VS(8 * IK_BLOCK);
  for (int64_t n0 = 0; n0 < n; n0 += IK_BLOCK) {
    const int64_t nb = std::min(IK_BLOCK, n - n0);
    ur_ik_block(D, T + 16 * n0, q6_ref + n0, nb, tp2, tr2, S.data(), QS.data(), VS.data());
    for (int64_t b = 0; b < nb; ++b) {
      const int64_t i = n0 + b;
      double some = 0.0;
      for (int br = 0; br < 8; ++br) some = std::max(some, VS[br * IK_BLOCK + b]);
      for (int br = 0; br < 8; ++br) {
        const bool keep = VS[br * IK_BLOCK + b] > 0.5;
        V[8 * i + br] = keep;
        const bool z = keep || some < 0.5;
        for (int j = 0; j < 6; ++j) Q[48 * i + 6 * br + j] = z ? QS[(6 * br + j) * IK_BLOCK + b] : 0.0;
      }
    }
  }
}

}  // namespace FK_NS
}  // namespace fk
