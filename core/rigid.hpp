// A pose test shared by the one-configuration collision code (collision.cpp) and the column-form
// kernels (scene_block.hpp). Internal linkage: kernels.cpp is compiled once per instruction set,
// and each copy must keep its own code.
#pragma once

namespace fk {
namespace {

// Whether a row-major 4x4 is exactly the identity (a robot mounted at the world's origin).
inline bool is_identity_pose(const double* A) {
  for (int k = 0; k < 16; ++k)
    if (A[k] != (k % 5 == 0 ? 1.0 : 0.0)) return false;
  return true;
}

}  // namespace
}  // namespace fk
