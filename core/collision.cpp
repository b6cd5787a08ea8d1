// Primitive signed distances; see collision.hpp and kinematics/collision/primitives.py.
#include "collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "rigid.hpp"

namespace fk {
namespace collision {
namespace {

constexpr double TINY = 1e-12;
constexpr double INF = std::numeric_limits<double>::infinity();

struct V {
  double x, y, z;
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};
inline V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V operator*(double s, V a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V cross(V a, V b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(V a) { return std::sqrt(dot(a, a)); }
inline V make(double a, double b, double c) { return {a, b, c}; }
inline void put(V a, double* w) { w[0] = a.x, w[1] = a.y, w[2] = a.z; }

// Pose helpers: T row-major 4x4.
inline V col(const double* T, int j) { return {T[j], T[4 + j], T[8 + j]}; }
inline V origin(const double* T) { return col(T, 3); }
inline V to_local(const double* T, V x) {
  V r = x - origin(T);
  return {dot(col(T, 0), r), dot(col(T, 1), r), dot(col(T, 2), r)};
}
inline V rot_local(const double* T, V d) { return {dot(col(T, 0), d), dot(col(T, 1), d), dot(col(T, 2), d)}; }
inline V to_world(const double* T, V x) {
  return {T[0] * x.x + T[1] * x.y + T[2] * x.z + T[3], T[4] * x.x + T[5] * x.y + T[6] * x.z + T[7],
          T[8] * x.x + T[9] * x.y + T[10] * x.z + T[11]};
}
inline V unit_or_z(V v) {
  const double n = norm(v);
  return n > TINY ? (1.0 / n) * v : make(0, 0, 1);
}

void segment_segment(V p1, V d1, V p2, V d2, double& s, double& t) {
  const V r = p1 - p2;
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r), c = dot(d1, r), b = dot(d1, d2);
  if (a <= TINY && e <= TINY) {
    s = t = 0.0;
    return;
  }
  if (a <= TINY) {
    s = 0.0;
    t = std::clamp(f / e, 0.0, 1.0);
    return;
  }
  if (e <= TINY) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
    return;
  }
  const double denom = a * e - b * b;
  s = denom > TINY * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  t = (b * s + f) / e;
  if (t < 0.0 || t > 1.0) {
    t = std::clamp(t, 0.0, 1.0);
    s = std::clamp((b * t - c) / a, 0.0, 1.0);
  }
}

// Distance from the segment a + t d (box coordinates) to the box [-h, h]; t of the closest point.
double segment_box(V a, V d, const double* h, double& tbest) {
  double ts[8];
  int n = 0;
  ts[n++] = 0.0;
  ts[n++] = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) continue;
    for (double sgn : {1.0, -1.0}) {
      const double t = (sgn * h[i] - a[i]) / d[i];
      if (t > 0.0 && t < 1.0) ts[n++] = t;
    }
  }
  std::sort(ts, ts + n);
  double best = INF;
  tbest = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double lo = ts[k], hi = ts[k + 1], mid = 0.5 * (lo + hi);
    double dd = 0.0, cd = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double x = a[i] + mid * d[i];
      if (x > h[i] || x < -h[i]) {
        const double off = x > h[i] ? a[i] - h[i] : a[i] + h[i];
        dd += d[i] * d[i];
        cd += off * d[i];
      }
    }
    const double t = dd > 0.0 ? std::clamp(-cd / dd, lo, hi) : lo;
    double f = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double e = std::max(std::abs(a[i] + t * d[i]) - h[i], 0.0);
      f += e * e;
    }
    if (f < best) best = f, tbest = t;
  }
  return std::sqrt(best);
}

// The least overlap over the separating axes of a segment and a box (box coordinates), >= 0 when
// they meet; n the axis to push the segment along.
double segment_box_depth(V a, V d, const double* h, V& n) {
  double best = INF;
  const V b = a + d;
  for (int k = 0; k < 6; ++k) {
    V ax = make(k == 0 || k == 3, k == 1 || k == 4, k == 2 || k == 5);
    if (k >= 3) {
      const V c = cross(d, ax);
      const double l = norm(c);
      if (l > TINY) ax = (1.0 / l) * c;
    }
    const double rb = std::abs(ax.x) * h[0] + std::abs(ax.y) * h[1] + std::abs(ax.z) * h[2];
    const double sa = dot(ax, a), sb = dot(ax, b);
    const double up = rb - std::min(sa, sb), down = std::max(sa, sb) + rb;
    const double o = std::min(up, down);
    if (o < best) best = o, n = up <= down ? ax : -1.0 * ax;
  }
  return best;
}

void capsule_parts(const double* T, const double* p, V& a0, V& d, double& r) {
  const V z = col(T, 2), c = origin(T);
  a0 = c - p[1] * z;
  d = (2.0 * p[1]) * z;
  r = p[0];
}

double capsule_capsule(const double* Ta, const double* pa, const double* Tb, const double* pb, double* wa,
                       double* wb) {
  V a0, da, b0, db;
  double ra, rb, s, t;
  capsule_parts(Ta, pa, a0, da, ra);
  capsule_parts(Tb, pb, b0, db, rb);
  segment_segment(a0, da, b0, db, s, t);
  const V x = a0 + s * da, y = b0 + t * db, u = unit_or_z(y - x);
  put(x + ra * u, wa);
  put(y - rb * u, wb);
  return norm(y - x) - ra - rb;
}

double capsule_box(const double* Ta, const double* pa, const double* Tb, const double* h, double* wa, double* wb) {
  V a0, da, n;
  double ra, t;
  capsule_parts(Ta, pa, a0, da, ra);
  const V la = to_local(Tb, a0), ld = rot_local(Tb, da);
  const double dist = segment_box(la, ld, h, t);
  const double depth = segment_box_depth(la, ld, h, n);
  if (depth > 0.0) {  // the segment enters the box
    const V e1 = la + ld;
    const V deep = dot(la, n) <= dot(e1, n) ? la : e1;
    put(to_world(Tb, deep + (-ra) * n), wa);
    put(to_world(Tb, deep + depth * n), wb);
    return -depth - ra;
  }
  const V x = la + t * ld;
  const V y = make(std::clamp(x.x, -h[0], h[0]), std::clamp(x.y, -h[1], h[1]), std::clamp(x.z, -h[2], h[2]));
  const V u = unit_or_z(y - x);
  put(to_world(Tb, x + ra * u), wa);
  put(to_world(Tb, y), wb);
  return dist - ra;
}

// The separating axis test's least overlap over the 15 axes of two boxes (negative: apart).
double box_box_overlap(const double* Ta, const double* ha, const double* Tb, const double* hb) {
  V axes[15];
  for (int i = 0; i < 3; ++i) axes[i] = col(Ta, i), axes[3 + i] = col(Tb, i);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const V c = cross(col(Ta, i), col(Tb, j));
      const double l = norm(c);
      axes[6 + 3 * i + j] = l > 1e-9 ? (1.0 / l) * c : col(Ta, 0);
    }
  const V gap = origin(Tb) - origin(Ta);
  double depth = INF;
  for (const V& ax : axes) {
    double ra = 0.0, rb = 0.0;
    for (int i = 0; i < 3; ++i) ra += std::abs(dot(ax, col(Ta, i))) * ha[i], rb += std::abs(dot(ax, col(Tb, i))) * hb[i];
    depth = std::min(depth, ra + rb - std::abs(dot(ax, gap)));
  }
  return depth;
}

double box_box(const double* Ta, const double* ha, const double* Tb, const double* hb, double* wa, double* wb) {
  const double depth = box_box_overlap(Ta, ha, Tb, hb);  // overlapping: the least overlap
  // apart: the least edge-against-box distance, both ways (also the witnesses when overlapping)
  double best = INF;
  for (int flip = 0; flip < 2; ++flip) {
    const double* T1 = flip ? Tb : Ta;
    const double* h1 = flip ? hb : ha;
    const double* T2 = flip ? Ta : Tb;
    const double* h2 = flip ? ha : hb;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      for (double sj : {-1.0, 1.0})
        for (double sk : {-1.0, 1.0}) {
          double p[3], dv[3] = {0, 0, 0};
          p[i] = -h1[i], p[j] = sj * h1[j], p[k] = sk * h1[k];
          dv[i] = 2.0 * h1[i];
          const V s = to_world(T1, make(p[0], p[1], p[2]));
          const V d = to_world(T1, make(dv[0], dv[1], dv[2])) - origin(T1);
          double t;
          const V ls = to_local(T2, s), ld = rot_local(T2, d);
          const double dist = segment_box(ls, ld, h2, t);
          if (dist < best) {
            best = dist;
            const V x = ls + t * ld;
            const V y = make(std::clamp(x.x, -h2[0], h2[0]), std::clamp(x.y, -h2[1], h2[1]), std::clamp(x.z, -h2[2], h2[2]));
            put(to_world(T2, flip ? y : x), wa);
            put(to_world(T2, flip ? x : y), wb);
          }
        }
    }
  }
  return depth >= 0.0 ? -depth : best;
}

double halfspace(const double* T, const double* p, int64_t kind, const double* H, double* w, double* wh) {
  const V n = col(H, 2), o = origin(H);
  double low = INF, r = 0.0;
  V lowp = make(0, 0, 0);
  if (kind == BOX) {
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0})
        for (double sz : {-1.0, 1.0}) {
          const V c = to_world(T, make(sx * p[0], sy * p[1], sz * p[2]));
          const double z = dot(c - o, n);
          if (z < low) low = z, lowp = c;
        }
  } else {
    V a0, d;
    capsule_parts(T, p, a0, d, r);
    for (const V& c : {a0, a0 + d}) {
      const double z = dot(c - o, n);
      if (z < low) low = z, lowp = c;
    }
  }
  put(lowp - r * n, w);
  put(lowp - low * n, wh);
  return low - r;
}

inline int rank(int64_t k) { return k == BOX ? 1 : (k == HALFSPACE ? 2 : 0); }

}  // namespace

double pair_distance(int64_t ka, const double* Ta, const double* pa, int64_t kb, const double* Tb, const double* pb,
                     double* wa, double* wb) {
  if (rank(ka) > rank(kb)) return pair_distance(kb, Tb, pb, ka, Ta, pa, wb, wa);
  const int a = rank(ka), b = rank(kb);
  if (b == 2) return a == 2 ? INF : halfspace(Ta, pa, ka, Tb, wa, wb);
  if (a == 0 && b == 0) return capsule_capsule(Ta, pa, Tb, pb, wa, wb);
  if (a == 0) return capsule_box(Ta, pa, Tb, pb, wa, wb);
  return box_box(Ta, pa, Tb, pb, wa, wb);
}

namespace {

// C = A B for rigid 4x4s (the last row stays 0 0 0 1: only the top three rows are computed).
inline void mul_rigid(const double* A, const double* B, double* C) {
  for (int i = 0; i < 3; ++i) {
    const double a0 = A[4 * i], a1 = A[4 * i + 1], a2 = A[4 * i + 2];
    for (int j = 0; j < 4; ++j) C[4 * i + j] = a0 * B[j] + a1 * B[4 + j] + a2 * B[8 + j];
    C[4 * i + 3] += A[4 * i + 3];
  }
  C[12] = C[13] = C[14] = 0.0;
  C[15] = 1.0;
}

}  // namespace

void world_poses(const Scene& s, int64_t c, double* P, double* L) {
  double tmp[16];
  for (int64_t r = 0; r < s.f; ++r) {
    const double* E = s.frames + (r * s.n + c) * 16;
    const int64_t up = s.frame_parent[r];
    if (up < 0)
      std::copy(E, E + 16, L + 16 * r);
    else
      mul_rigid(L + 16 * up, E, L + 16 * r);
  }
  for (int64_t i = 0; i < s.g; ++i) {
    const int64_t f = s.frame_of[i];
    if (f < 0) {
      std::copy(s.right + 16 * i, s.right + 16 * i + 16, P + 16 * i);
      continue;
    }
    const double* mount = s.left + 16 * i;
    const double* link = L + 16 * f;
    if (is_identity_pose(mount)) {
      mul_rigid(link, s.right + 16 * i, P + 16 * i);
    } else {
      mul_rigid(mount, link, tmp);
      mul_rigid(tmp, s.right + 16 * i, P + 16 * i);
    }
  }
}

namespace {

// A lower bound of the pair's distance from bounding spheres (a half-space: the centre's height).
inline double lower_bound(const Scene& s, const double* P, int64_t ia, int64_t ib) {
  const double* Ta = P + 16 * ia;
  const double* Tb = P + 16 * ib;
  if (s.kinds[ib] == HALFSPACE) std::swap(Ta, Tb), std::swap(ia, ib);
  if (s.kinds[ia] == HALFSPACE) return dot(origin(Tb) - origin(Ta), col(Ta, 2)) - s.bound[ib];
  return norm(origin(Tb) - origin(Ta)) - s.bound[ia] - s.bound[ib];
}

}  // namespace

namespace {

// Pair k's signed distance in the configuration whose world poses are P; witnesses into wa, wb.
inline double pair_at(const Scene& s, const double* P, int64_t k, double* wa, double* wb) {
  const int64_t ia = s.pairs[2 * k], ib = s.pairs[2 * k + 1];
  return pair_distance(s.kinds[ia], P + 16 * ia, s.params + 3 * ia, s.kinds[ib], P + 16 * ib, s.params + 3 * ib, wa,
                       wb);
}

// fn(c, P) for each configuration c in [begin, end), P its shapes' world poses.
template <class Fn>
void each_configuration(const Scene& s, int64_t begin, int64_t end, Fn fn) {
  std::vector<double> buf(16 * (s.g + s.f));
  for (int64_t c = begin; c < end; ++c) {
    world_poses(s, c, buf.data(), buf.data() + 16 * s.g);
    fn(c, buf.data());
  }
}

}  // namespace

// Configuration c's answers from its world poses P (g, 16).
void distances_one(const Scene& s, const double* P, int64_t c, double* d, double* W) {
  double wa[3], wb[3];
  for (int64_t k = 0; k < s.p; ++k) {
    d[c * s.p + k] = pair_at(s, P, k, wa, wb);
    if (W) std::copy(wa, wa + 3, W + (c * s.p + k) * 6), std::copy(wb, wb + 3, W + (c * s.p + k) * 6 + 3);
  }
}

void distances(const Scene& s, int64_t begin, int64_t end, double* d, double* W) {
  each_configuration(s, begin, end, [&](int64_t c, const double* P) { distances_one(s, P, c, d, W); });
}

// Whether two boxes meet (touching counts): the separating axis test in A's frame, R = AᵀB and
// |R| computed once (Gottschalk's OBB test; the axes need no normalizing for a yes/no answer).
bool boxes_meet(const double* Ta, const double* a, const double* Tb, const double* b) {
  double R[3][3], AR[3][3], t[3];
  const V g = origin(Tb) - origin(Ta);
  for (int i = 0; i < 3; ++i) {
    t[i] = dot(col(Ta, i), g);
    for (int j = 0; j < 3; ++j) {
      R[i][j] = dot(col(Ta, i), col(Tb, j));
      AR[i][j] = std::abs(R[i][j]) + 1e-12;  // parallel edges: their cross product is ~0, not noise
    }
  }
  for (int i = 0; i < 3; ++i)
    if (std::abs(t[i]) > a[i] + b[0] * AR[i][0] + b[1] * AR[i][1] + b[2] * AR[i][2]) return false;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t[0] * R[0][j] + t[1] * R[1][j] + t[2] * R[2][j]) >
        a[0] * AR[0][j] + a[1] * AR[1][j] + a[2] * AR[2][j] + b[j])
      return false;
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = a[i1] * AR[i2][j] + a[i2] * AR[i1][j];
      const double rb = b[j1] * AR[i][j2] + b[j2] * AR[i][j1];
      if (std::abs(t[i2] * R[i1][j] - t[i1] * R[i2][j]) > ra + rb) return false;
    }
  }
  return true;
}

// Whether pair k is within margin: two boxes at margin 0 by the separating axis test alone (touching
// counts, as d <= 0 does), everything else by its distance.
bool pair_within(const Scene& s, const double* P, int64_t k, double margin) {
  const int64_t ia = s.pairs[2 * k], ib = s.pairs[2 * k + 1];
  if (margin == 0.0 && s.kinds[ia] == BOX && s.kinds[ib] == BOX)
    return boxes_meet(P + 16 * ia, s.params + 3 * ia, P + 16 * ib, s.params + 3 * ib);
  if (rank(s.kinds[ia]) == 0 && rank(s.kinds[ib]) == 0) {  // two capsules: squared distances, no root
    V a0, da, b0, db;
    double ra, rb, u, v;
    capsule_parts(P + 16 * ia, s.params + 3 * ia, a0, da, ra);
    capsule_parts(P + 16 * ib, s.params + 3 * ib, b0, db, rb);
    segment_segment(a0, da, b0, db, u, v);
    const V gap = (b0 + v * db) - (a0 + u * da);
    const double reach = ra + rb + margin;
    return reach >= 0.0 && dot(gap, gap) <= reach * reach;
  }
  double wa[3], wb[3];
  return pair_at(s, P, k, wa, wb) <= margin;
}

bool any_within_one(const Scene& s, const double* P, double margin) {
  for (int64_t k = 0; k < s.p; ++k)
    if (lower_bound(s, P, s.pairs[2 * k], s.pairs[2 * k + 1]) <= margin && pair_within(s, P, k, margin)) return true;
  return false;
}

void least_one(const Scene& s, const double* P, int64_t c, double* d, int64_t* pair, double* W) {
  double wa[3], wb[3], best = INF;
  int64_t bk = -1;
  for (int64_t k = 0; k < s.p; ++k) {
    if (lower_bound(s, P, s.pairs[2 * k], s.pairs[2 * k + 1]) >= best) continue;
    const double v = pair_at(s, P, k, wa, wb);
    if (v < best) {
      best = v, bk = k;
      std::copy(wa, wa + 3, W + c * 6), std::copy(wb, wb + 3, W + c * 6 + 3);
    }
  }
  d[c] = best;
  pair[c] = bk;
}

void any_within(const Scene& s, int64_t begin, int64_t end, double margin, bool* hit) {
  each_configuration(s, begin, end, [&](int64_t c, const double* P) { hit[c] = any_within_one(s, P, margin); });
}

void least(const Scene& s, int64_t begin, int64_t end, double* d, int64_t* pair, double* W) {
  each_configuration(s, begin, end, [&](int64_t c, const double* P) { least_one(s, P, c, d, pair, W); });
}

void distances_at(const Scene& s, const double* P, int64_t n, double* d, double* W) {
  for (int64_t c = 0; c < n; ++c) distances_one(s, P + 16 * s.g * c, c, d, W);
}

void least_at(const Scene& s, const double* P, int64_t n, double* d, int64_t* pair, double* W) {
  for (int64_t c = 0; c < n; ++c) least_one(s, P + 16 * s.g * c, c, d, pair, W);
}

}  // namespace collision
}  // namespace fk
