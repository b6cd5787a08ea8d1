// The kernels compiled once per instruction set (kernels.cpp, namespace fk::base and fk::avx2),
// picked at run time by module.cpp.
#pragma once
#include <cstdint>

#define FK_KERNEL_DECLS                                                                                    \
  int64_t chain_blocks(const double* q, int64_t n, int64_t dof, const double* P, double* out, double* J,   \
                       int nt);                                                                            \
  bool chain_one(const double* q, int64_t dof, const double* P, double* T, double* J);                     \
  void ur_ik_serial(const double* rows, const double* T, const double* q6_ref, int64_t n, double tol,      \
                    double* Q, bool* V);                                                                   \
  void sincos_array(const double* v, int64_t n, double* c, double* s);                                     \
  void atan2_array(const double* y, const double* x, int64_t n, double* out);

namespace fk {
namespace base {
FK_KERNEL_DECLS
}
namespace avx2 {
FK_KERNEL_DECLS
}
}  // namespace fk
