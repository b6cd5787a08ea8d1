// The kernels compiled once per instruction set (kernels.cpp, namespace fk::base and fk::avx2),
// picked at run time by module.cpp.
#pragma once
#include <cstdint>

namespace fk {
// A scene's link rows and shapes for scene_poses_block (see kinematics/collision/packed.py): row f
// is the packed chain P[off[f]:off[f + 1]] reading columns chain_q[f] = (first, count) of q, from
// row frame_parent[f]'s pose (-1: the robot's base); shape i's pose is left_i @ row frame_of[i] @
// right_i (right_i alone where frame_of[i] is -1).
struct SceneChains {
  const double* P;
  const int64_t* off;
  const int64_t* chain_q;
  const int64_t* frame_parent;
  int64_t nf;
  const int64_t* frame_of;
  const double* left;
  const double* right;
  int64_t g;
};
}  // namespace fk

#define FK_KERNEL_DECLS                                                                                    \
  int64_t chain_blocks(const double* q, int64_t n, int64_t dof, const double* P, double* out, double* J,   \
                       int nt);                                                                            \
  bool chain_one(const double* q, int64_t dof, const double* P, double* T, double* J);                     \
  void ur_ik_serial(const double* rows, const double* T, const double* q6_ref, int64_t n, double tol,      \
                    double* Q, bool* V);                                                                   \
  void sincos_array(const double* v, int64_t n, double* c, double* s);                                     \
  void sincos_precise_array(const double* v, int64_t n, double* c, double* s);                             \
  void atan2_array(const double* y, const double* x, int64_t n, double* out);                             \
  int64_t scene_work_doubles(const SceneChains& s, int64_t dof);                                           \
  int64_t scene_soa_doubles(int64_t g);                                                                    \
  void scene_poses_block(const SceneChains& s, const double* q, int64_t nb, int64_t dof, double* work,      \
                         double* soa, double* out);                                                        \
  void capsule_pairs_within(const double* soa, int64_t nb, const int64_t* pairs, int64_t np,               \
                            const double* params, const double* bound, double margin, double* acc);        \
  void sphere_bounds_within(const double* soa, int64_t nb, const int64_t* pairs, int64_t np,               \
                            const int64_t* kinds, const double* bound, double margin, double* near);       \
  int64_t pose_row_stride();

namespace fk {
namespace base {
FK_KERNEL_DECLS
}
namespace avx2 {
FK_KERNEL_DECLS
}
}  // namespace fk
