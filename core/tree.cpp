#include "tree.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace fk {

namespace {

enum { PAR = 0, STAMP = 1, CHANGED = 2, CLOCK = 3, PATH = 4 };

struct View {
  const RootArrays& a;
  int64_t* row(int r) const { return a.I + r * a.cap; }
  double* edge(int64_t i) const { return a.ER + 16 * i; }
  double* root(int64_t i) const { return a.ER + 16 * (a.cap + i); }
};

// R[i] stamped after every change on its path to the root.
bool fresh(const View& v, int64_t i) {
  const int64_t s = v.row(STAMP)[i];
  for (int64_t k = i; k > 0; k = v.row(PAR)[k])
    if (v.row(CHANGED)[k] >= s) return false;
  return true;
}

// Make R[i] fresh, recomputing the stale part of its path from the root down.
void make_fresh(const View& v, int64_t i) {
  if (i == 0 || fresh(v, i)) return;
  int64_t *par = v.row(PAR), *stamp = v.row(STAMP), *changed = v.row(CHANGED), *path = v.row(PATH);
  int64_t d = 0;
  for (int64_t k = i; k > 0; k = par[k]) path[d++] = k;
  int64_t m = 0;
  for (int64_t k = d - 1; k >= 0; --k) {
    const int64_t n = path[k];
    m = std::max(m, changed[n]);
    if (stamp[n] > m) continue;  // fresh: every change on its path came before it
    const double *P = v.root(par[n]), *Q = v.edge(n);
    double* O = v.root(n);
    for (int r = 0; r < 3; ++r) {
      const double x0 = P[4 * r], x1 = P[4 * r + 1], x2 = P[4 * r + 2], x3 = P[4 * r + 3];
      for (int c = 0; c < 3; ++c) O[4 * r + c] = (x0 * Q[c] + x1 * Q[4 + c]) + x2 * Q[8 + c];
      O[4 * r + 3] = ((x0 * Q[3] + x1 * Q[7]) + x2 * Q[11]) + x3;
    }
    stamp[n] = m = ++v.row(CLOCK)[0];  // the frames below see this one as changed no later than now
  }
}

bool orthonormal(const double* a, const double* b, const double* c, double tol) {
  // NaN fails every comparison; a reflection passes (the callers decide about it)
  return std::fabs(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] - 1.0) <= tol &&
         std::fabs(b[0] * b[0] + b[1] * b[1] + b[2] * b[2] - 1.0) <= tol &&
         std::fabs(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - 1.0) <= tol &&
         std::fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) <= tol &&
         std::fabs(a[0] * c[0] + a[1] * c[1] + a[2] * c[2]) <= tol &&
         std::fabs(b[0] * c[0] + b[1] * c[1] + b[2] * c[2]) <= tol;
}

}  // namespace

void root_lookup(const RootArrays& a, int64_t t, int64_t s, double* out) {
  const View v{a};
  make_fresh(v, t);
  make_fresh(v, s);
  const double *A = v.root(t), *B = v.root(s);  // out = A^-1 B for rigid A, no inverse formed
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[4 * r + c] = A[r] * B[c] + A[4 + r] * B[4 + c] + A[8 + r] * B[8 + c];
    out[4 * r + 3] = A[r] * (B[3] - A[3]) + A[4 + r] * (B[7] - A[7]) + A[8 + r] * (B[11] - A[11]);
  }
  out[12] = out[13] = out[14] = 0.0;
  out[15] = 1.0;
}

void root_pose(const RootArrays& a, int64_t i, double* out) {
  const View v{a};
  make_fresh(v, i);
  const double* R = v.root(i);
  for (int k = 0; k < 16; ++k) out[k] = R[k];
}

bool root_set_checked(const RootArrays& a, int64_t i, const double* P, int64_t rs, int64_t cs, double tol) {
  auto p = [&](int r, int c) { return P[r * rs + c * cs]; };
  const double c0[3] = {p(0, 0), p(1, 0), p(2, 0)}, c1[3] = {p(0, 1), p(1, 1), p(2, 1)},
               c2[3] = {p(0, 2), p(1, 2), p(2, 2)};
  if (!orthonormal(c0, c1, c2, tol)) return false;
  for (int r = 0; r < 3; ++r)
    if (!std::isfinite(p(r, 3))) return false;
  if (p(3, 0) != 0.0 || p(3, 1) != 0.0 || p(3, 2) != 0.0 || p(3, 3) != 1.0) return false;
  const View v{a};
  double* E = v.edge(i);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) E[4 * r + c] = p(r, c);
  v.row(CHANGED)[i] = ++v.row(CLOCK)[0];
  return true;
}

namespace {

struct Pose7 {
  double x, y, z, qx, qy, qz, qw;
};

// a o b, as frames/pose7.py's compose7 (the same operations in the same order)
Pose7 compose(const Pose7& a, const Pose7& b) {
  double cx = a.qy * b.z - a.qz * b.y, cy = a.qz * b.x - a.qx * b.z, cz = a.qx * b.y - a.qy * b.x;
  cx = cx * 2.0, cy = cy * 2.0, cz = cz * 2.0;
  const double dx = a.qy * cz - a.qz * cy, dy = a.qz * cx - a.qx * cz, dz = a.qx * cy - a.qy * cx;
  return {a.x + b.x + a.qw * cx + dx,
          a.y + b.y + a.qw * cy + dy,
          a.z + b.z + a.qw * cz + dz,
          a.qw * b.qx + a.qx * b.qw + a.qy * b.qz - a.qz * b.qy,
          a.qw * b.qy - a.qx * b.qz + a.qy * b.qw + a.qz * b.qx,
          a.qw * b.qz + a.qx * b.qy - a.qy * b.qx + a.qz * b.qw,
          a.qw * b.qw - a.qx * b.qx - a.qy * b.qy - a.qz * b.qz};
}

// a^-1, as pose7.py's inverse7
Pose7 inverse(const Pose7& a) {
  const double px = -a.x, py = -a.y, pz = -a.z, ux = -a.qx, uy = -a.qy, uz = -a.qz;
  const double cx = 2.0 * (uy * pz - uz * py), cy = 2.0 * (uz * px - ux * pz), cz = 2.0 * (ux * py - uy * px);
  const double dx = uy * cz - uz * cy, dy = uz * cx - ux * cz, dz = ux * cy - uy * cx;
  return {px + a.qw * cx + dx, py + a.qw * cy + dy, pz + a.qw * cz + dz, ux, uy, uz, a.qw};
}

constexpr double LERP_DOT = 0.9995;  // frames/time_cache.py's _LERP_DOT

// shortest-path slerp, as time_cache.py's slerp_floats
void slerp(const double* q0, const double* q1, double u, double* o) {
  double dot = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
  double s1 = 1.0;
  if (dot < 0.0) dot = -dot, s1 = -1.0;
  double w0, w1;
  if (dot > LERP_DOT) {
    w0 = 1.0 - u, w1 = u * s1;
  } else {
    const double th = std::acos(dot), sn = std::sin(th);
    w0 = std::sin((1.0 - u) * th) / sn, w1 = std::sin(u * th) / sn * s1;
  }
  for (int i = 0; i < 4; ++i) o[i] = w0 * q0[i] + w1 * q1[i];
  const double n = std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3]);
  for (int i = 0; i < 4; ++i) o[i] = o[i] / n;
}

Pose7 load7(const double* v) { return {v[0], v[1], v[2], v[3], v[4], v[5], v[6]}; }

// The pose between samples a and b (7 values each) at fraction u: lerp and slerp, as
// time_cache.py's EdgeCache.at.
Pose7 between(const double* a, const double* b, double u) {
  double q[4];
  slerp(a + 3, b + 3, u, q);
  return {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2]), q[0], q[1], q[2], q[3]};
}

// p as a 4x4 (row-major), as _buffer_walk.py's _matrix.
void to_matrix(const Pose7& p, double* o) {
  const double qx = p.qx, qy = p.qy, qz = p.qz, qw = p.qw;
  o[0] = 1 - 2 * (qy * qy + qz * qz), o[1] = 2 * (qx * qy - qz * qw), o[2] = 2 * (qx * qz + qy * qw), o[3] = p.x;
  o[4] = 2 * (qx * qy + qz * qw), o[5] = 1 - 2 * (qx * qx + qz * qz), o[6] = 2 * (qy * qz - qx * qw), o[7] = p.y;
  o[8] = 2 * (qx * qz - qy * qw), o[9] = 2 * (qy * qz + qx * qw), o[10] = 1 - 2 * (qx * qx + qy * qy), o[11] = p.z;
  o[12] = o[13] = o[14] = 0.0;
  o[15] = 1.0;
}

// E_top o ... o E_bottom of a path's edges at t; false where one has no data.
bool fold(const EdgeView* e, int64_t n, double t, Pose7& pose) {
  pose = {0, 0, 0, 0, 0, 0, 1};
  for (int64_t k = 0; k < n; ++k) {
    Pose7 edge;
    if (e[k].pose != nullptr) {
      edge = load7(e[k].pose);
    } else {
      const double* st = e[k].stamps;
      const int64_t m = e[k].n;
      if (m == 0 || !(t >= st[0] && t <= st[m - 1])) return false;
      const int64_t i = std::upper_bound(st, st + m, t) - st - 1;  // bisect_right - 1
      const double* a = e[k].rows + 7 * i;
      edge = (st[i] == t) ? load7(a) : between(a, a + 7, (t - st[i]) / (st[i + 1] - st[i]));
    }
    pose = compose(edge, pose);
  }
  return true;
}

}  // namespace

bool buffer_lookup_one(const EdgeView* src, int64_t ns, const EdgeView* tgt, int64_t nt, double t, double* out) {
  Pose7 pose, up;
  if (!fold(src, ns, t, pose) || !fold(tgt, nt, t, up)) return false;
  to_matrix(nt > 0 ? compose(inverse(up), pose) : pose, out);
  return true;
}

void buffer_lookup_sorted(const BufferOps& ops, const double* times, const int64_t* order, int64_t n, double* out) {
  std::vector<int64_t> ptr(ops.offsets, ops.offsets + ops.n_edges);
  for (int64_t m = 0; m < n; ++m) {
    const double t = times[m];
    Pose7 src{0, 0, 0, 0, 0, 0, 1}, tgt{0, 0, 0, 0, 0, 0, 1};
    for (int64_t k = 0; k < ops.n_ops; ++k) {
      Pose7 e;
      if (ops.kinds[k] == 0) {
        e = load7(ops.statics + 7 * ops.args[k]);
      } else {
        const int64_t d = ops.args[k], lo = ops.offsets[d], hi = ops.offsets[d + 1];
        int64_t i = ptr[d];
        while (i + 1 < hi && ops.stamps[i + 1] <= t) ++i;
        ptr[d] = i;
        const double* a = ops.values + 7 * i;
        if (ops.stamps[i] == t || i + 1 >= hi || i < lo)
          e = load7(a);
        else
          e = between(a, a + 7, (t - ops.stamps[i]) / (ops.stamps[i + 1] - ops.stamps[i]));
      }
      if (k < ops.n_source)
        src = compose(e, src);
      else
        tgt = compose(e, tgt);
    }
    to_matrix(compose(inverse(tgt), src), out + 16 * order[m]);
  }
}

}  // namespace fk
