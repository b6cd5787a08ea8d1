// Levenberg-Marquardt runs for kinematics/ik.py: one step (J^T J + lambda diag(J^T J) + 1e-12 I) dq
// = J^T e, lambda shrinking after a better step and growing after a worse one, iterates kept inside
// the limits, the same stopping rules as the numpy loop there.
#pragma once
#include <cstdint>

namespace fk {

struct LmOptions {
  double tol2p, tol2r, lam0, factor;
  int64_t max_iter;
  bool respect;
  const double* w = nullptr;  // 6 weights of the error's components (position, rotation), or none
};

struct LmResult {
  double cost;
  bool converged;
  int64_t steps;
};

// err (6) = the position error G o - T o, then the rotation vector of R_G R_T^T (near pi from
// Shepperd's quaternion). T and G row-major 4x4.
void pose_error(const double* T, const double* G, double* err);

// A x = b for a small symmetric positive definite A (n x n, row-major, overwritten by its
// Cholesky factor); false when A is not positive definite.
bool solve_spd(double* A, const double* b, double* x, int64_t n);

// One run from q (overwritten with the result) toward the target G. With weights o.w, the error
// and the Jacobian's rows are scaled by them: the run minimises the weighted error, and the
// tolerances hold for the weighted components (a weight 0 leaves its component free).
LmResult lm_run(const double* P, int64_t dof, const double* G, double* q, const double* lo, const double* hi,
                const LmOptions& o);

}  // namespace fk
