// Root poses of a FrameTree kept fresh by change stamps (frames/tree_cache.py's RootCache), and
// the TransformBuffer's lookup of many sorted times (frames/buffer.py).
#pragma once
#include <cstdint>

namespace fk {

// I (5, cap) int64 rows: parent, stamp, changed, the clock in I[3, 0], a scratch row for a path.
// ER (2, cap, 4, 4): edges, root poses.
struct RootArrays {
  int64_t* I;
  double* ER;
  int64_t cap;
};

void root_lookup(const RootArrays& a, int64_t t, int64_t s, double* out);
void root_pose(const RootArrays& a, int64_t i, double* out);
// P given by element strides (in doubles); false, nothing written, when P is not rigid.
bool root_set_checked(const RootArrays& a, int64_t i, const double* P, int64_t rs, int64_t cs, double tol);

struct BufferOps {
  const int64_t* kinds;  // 0 static (statics[args[k]]), 1 dynamic edge args[k]
  const int64_t* args;
  int64_t n_ops, n_source;
  const double* statics;  // (ns, 7)
  const double* stamps;   // all samples, edge after edge
  const double* values;   // (samples, 7)
  const int64_t* offsets;  // (edges + 1,)
  int64_t n_edges;
};

// out[order[m]] (4, 4) for the sorted times[m], m < n.
void buffer_lookup_sorted(const BufferOps& ops, const double* times, const int64_t* order, int64_t n, double* out);

// One edge of a path for a lookup at one time: a static pose (7 values) or a dynamic edge's
// samples (n stamps, n rows of 7 values).
struct EdgeView {
  const double* pose;  // static: 7 values; null for a dynamic edge
  const double* stamps;
  const double* rows;
  int64_t n;
};

// T_target_source (4, 4, row-major) at time t from the edges up from the source (src, bottom
// first) and up from the target (tgt); false when a dynamic edge has no data at t.
bool buffer_lookup_one(const EdgeView* src, int64_t ns, const EdgeView* tgt, int64_t nt, double t, double* out);

}  // namespace fk
