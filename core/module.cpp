// frames._core: the compiled core's Python bindings (nanobind). The Python side checks every
// argument once at the public boundary (frames/backend.py and its callers) and passes arrays in
// the one layout these functions take (float64, C-contiguous); nanobind refuses any other with a
// TypeError rather than converting an output into a copy that would be dropped.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "collision.hpp"
#include "kernels.hpp"
#include "latency.hpp"
#include "lm.hpp"
#include "tree.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

template <class T, class... Extra>
using Arr = nb::ndarray<T, nb::c_contig, nb::device::cpu, Extra...>;
using F = Arr<double>;         // outputs (writeable)
using CF = Arr<const double>;  // inputs
using I64 = Arr<int64_t>;
using CI64 = Arr<const int64_t>;
using B = Arr<bool>;

bool has_avx2() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
#else
  return false;
#endif
}

bool use_avx2 = has_avx2();

int64_t chain_blocks(const double* q, int64_t n, int64_t dof, const double* P, double* out, double* J, int nt) {
  return use_avx2 ? fk::avx2::chain_blocks(q, n, dof, P, out, J, nt) : fk::base::chain_blocks(q, n, dof, P, out, J, nt);
}

void ur_ik_serial(const double* rows, const double* T, const double* q6, int64_t n, double tol, double* Q, bool* V) {
  if (use_avx2)
    fk::avx2::ur_ik_serial(rows, T, q6, n, tol, Q, V);
  else
    fk::base::ur_ik_serial(rows, T, q6, n, tol, Q, V);
}

// fn(i, s, e) on consecutive slices [s, e) of [0, n) (cut at multiples of align), one per thread
// (this one included); returns the number of slices.
template <class Fn>
int64_t split_run(int64_t n, int64_t align, int threads, Fn fn) {
  align = std::max<int64_t>(align, 1);
  const int64_t k = std::max<int64_t>(1, std::min<int64_t>(threads, n / align));
  if (k <= 1) {
    fn(0, 0, n);
    return 1;
  }
  std::vector<int64_t> cut(k + 1);
  for (int64_t i = 0; i < k; ++i) cut[i] = std::min(n, (n * i / k) / align * align);
  cut[k] = n;
  std::vector<std::thread> pool;
  for (int64_t i = 1; i < k; ++i)
    if (cut[i + 1] > cut[i]) pool.emplace_back(fn, i, cut[i], cut[i + 1]);
  fn(0, cut[0], cut[1]);
  for (auto& t : pool) t.join();
  return k;
}

template <class A>
int64_t dim(const A& a, size_t i) { return a.ndim() > i ? static_cast<int64_t>(a.shape(i)) : 0; }

// The first bad row over the slices' findings (-1 each where none), or -1.
int64_t first_bad(const std::vector<int64_t>& found) {
  int64_t bad = -1;
  for (int64_t r : found)
    if (r >= 0 && (bad < 0 || r < bad)) bad = r;
  return bad;
}

// Poses out (n, 4, 4) and, with J (n, 6, dof), Jacobians of q (n, dof); the first row of q that
// holds NaN or infinity, or -1 (the outputs then are not to be used).
int64_t fk_batch(CF q, CF P, std::optional<F> out, std::optional<F> J, int nt, int threads) {
  const int64_t n = dim(q, 0), dof = dim(q, 1);
  const double *qd = q.data(), *Pd = P.data();
  double *od = out ? out->data() : nullptr, *Jd = J ? J->data() : nullptr;
  std::vector<int64_t> found(std::max(threads, 1), -1);
  {
    nb::gil_scoped_release unlocked;
    split_run(n, 128, threads, [&](int64_t i, int64_t s, int64_t e) {
      const int64_t r =
          chain_blocks(qd + s * dof, e - s, dof, Pd, od ? od + 16 * s : nullptr, Jd ? Jd + 6 * dof * s : nullptr, nt);
      found[i] = r >= 0 ? s + r : -1;
    });
  }
  return first_bad(found);
}

// Several chains (packed one after another in P, chain f at P[offsets[f]:offsets[f + 1]]) for
// the configurations q (n, dof) into out (F, n, 4, 4): Robot.fk_all. -1, or the first bad row.
int64_t fk_chains(CF q, CF P, CI64 offsets, F out, int threads) {
  const int64_t n = dim(q, 0), dof = dim(q, 1), nf = static_cast<int64_t>(offsets.shape(0)) - 1;
  const double *qd = q.data(), *Pd = P.data();
  const int64_t* off = offsets.data();
  double* od = out.data();
  int64_t bad = -1;
  {
    nb::gil_scoped_release unlocked;
    if (n == 1) {
      if (fk::base::chain_one(qd, dof, Pd + off[0], od, nullptr))
        for (int64_t f = 1; f < nf; ++f) fk::base::chain_one(qd, dof, Pd + off[f], od + 16 * f, nullptr);
      else
        bad = 0;
    } else {
      std::vector<int64_t> found(std::max(threads, 1), -1);
      split_run(n, 128, threads, [&](int64_t i, int64_t s, int64_t e) {
        for (int64_t f = 0; f < nf && found[i] < 0; ++f) {
          const int64_t r = chain_blocks(qd + s * dof, e - s, dof, Pd + off[f], od + 16 * (f * n + s), nullptr, 0);
          found[i] = r >= 0 ? s + r : -1;
        }
      });
      bad = first_bad(found);
    }
  }
  return bad;
}

void ur_ik(CF rows, CF T, CF q6, double tol, F Q, B V, int threads) {
  const int64_t n = dim(T, 0);
  const double *rd = rows.data(), *Td = T.data(), *qd = q6.data();
  double* Qd = Q.data();
  bool* Vd = V.data();
  nb::gil_scoped_release unlocked;
  split_run(n, 64, threads, [&](int64_t, int64_t s, int64_t e) {
    ur_ik_serial(rd, Td + 16 * s, qd + s, e - s, tol, Qd + 48 * s, Vd + 8 * s);
  });
}

// Weights: an empty array for none, else six (checked by kinematics/ik.py).
fk::LmOptions lm_options(double tol2p, double tol2r, int64_t max_iter, double lam0, double factor, bool respect,
                         CF w) {
  return fk::LmOptions{tol2p, tol2r, lam0, factor, max_iter, respect, dim(w, 0) == 6 ? w.data() : nullptr};
}

// Independent LM runs, one per row of q (overwritten), side by side on threads.
void lm_runs(CF P, CF targets, F q, CF lo, CF hi, double tol2p, double tol2r, int64_t max_iter, double lam0,
             double factor, bool respect, CF w, F cost, B conv, I64 steps, int threads) {
  const int64_t m = dim(q, 0), dof = dim(q, 1);
  const fk::LmOptions o = lm_options(tol2p, tol2r, max_iter, lam0, factor, respect, w);
  const double *Pd = P.data(), *G = targets.data(), *l = lo.data(), *h = hi.data();
  double *qd = q.data(), *cd = cost.data();
  bool* vd = conv.data();
  int64_t* sd = steps.data();
  nb::gil_scoped_release unlocked;
  split_run(m, 1, threads, [&](int64_t, int64_t s, int64_t e) {
    for (int64_t r = s; r < e; ++r) {
      const fk::LmResult res = fk::lm_run(Pd, dof, G + 16 * r, qd + dof * r, l, h, o);
      cd[r] = res.cost, vd[r] = res.converged, sd[r] = res.steps;
    }
  });
}

// The latency path of one target: the start (q0, or the middle of the limits lim (dof, 2) when q0
// is empty; 0 for an unbounded joint; moved onto the limits when respect), one run, the errors of
// the answer: (cost, converged, steps, position error, rotation error); q receives the answer.
std::tuple<double, bool, int64_t, double, double> lm_solve_one(CF P, CF target, CF q0, CF lim, F q, double tol2p,
                                                               double tol2r, int64_t max_iter, double lam0,
                                                               double factor, bool respect, CF w) {
  const int64_t dof = dim(q, 0);
  const double* L = lim.data();
  std::vector<double> lo(dof), hi(dof);
  double* qd = q.data();
  for (int64_t i = 0; i < dof; ++i) {
    lo[i] = L[2 * i], hi[i] = L[2 * i + 1];
    double v;
    if (dim(q0, 0) > 0)
      v = q0.data()[i];
    else if (std::isfinite(lo[i]) && std::isfinite(hi[i]))
      v = 0.5 * (lo[i] + hi[i]);
    else
      v = 0.0;
    qd[i] = respect ? std::min(std::max(v, lo[i]), hi[i]) : v;
  }
  const fk::LmResult r =
      fk::lm_run(P.data(), dof, target.data(), qd, lo.data(), hi.data(), lm_options(tol2p, tol2r, max_iter, lam0, factor, respect, w));
  double T[16], e[6];
  fk::base::chain_one(qd, dof, P.data(), T, nullptr);
  fk::pose_error(T, target.data(), e);
  const double pe = std::sqrt((e[0] * e[0] + e[1] * e[1]) + e[2] * e[2]);
  const double re = std::sqrt((e[3] * e[3] + e[4] * e[4]) + e[5] * e[5]);
  return {r.cost, r.converged, r.steps, pe, re};
}

// Collision queries over configurations (see core/collision.hpp for the layout); shapes, pairs and
// frame indices are checked by the Python side (kinematics/collision/queries.py).
struct CollisionArgs {
  CF frames;
  CI64 frame_parent, frame_of;
  CF left, right;
  CI64 kinds;
  CF params, bound;
  CI64 pairs;
  fk::collision::Scene scene(int64_t n) const {
    return fk::collision::Scene{frames.data(), frame_parent.data(), dim(frame_parent, 0), n,
                                dim(kinds, 0), frame_of.data(),     left.data(),          right.data(),
                                kinds.data(),  params.data(),       bound.data(),         pairs.data(),
                                dim(pairs, 0)};
  }
};

void collision_distances(CF frames, CI64 frame_parent, CI64 frame_of, CF left, CF right, CI64 kinds, CF params, CF bound, CI64 pairs,
                         int64_t n, F d, std::optional<F> W, int threads) {
  const auto s = CollisionArgs{frames, frame_parent, frame_of, left, right, kinds, params, bound, pairs}.scene(n);
  double* dd = d.data();
  double* w = W ? W->data() : nullptr;
  nb::gil_scoped_release unlocked;
  split_run(n, 16, threads, [&](int64_t, int64_t b, int64_t e) { fk::collision::distances(s, b, e, dd, w); });
}

void collision_any(CF frames, CI64 frame_parent, CI64 frame_of, CF left, CF right, CI64 kinds, CF params, CF bound, CI64 pairs, int64_t n,
                   double margin, B hit, int threads) {
  const auto s = CollisionArgs{frames, frame_parent, frame_of, left, right, kinds, params, bound, pairs}.scene(n);
  bool* h = hit.data();
  nb::gil_scoped_release unlocked;
  split_run(n, 16, threads, [&](int64_t, int64_t b, int64_t e) { fk::collision::any_within(s, b, e, margin, h); });
}

void collision_least(CF frames, CI64 frame_parent, CI64 frame_of, CF left, CF right, CI64 kinds, CF params, CF bound, CI64 pairs, int64_t n,
                     F d, I64 pair, F W, int threads) {
  const auto s = CollisionArgs{frames, frame_parent, frame_of, left, right, kinds, params, bound, pairs}.scene(n);
  double* dd = d.data();
  int64_t* pp = pair.data();
  double* w = W.data();
  nb::gil_scoped_release unlocked;
  split_run(n, 16, threads, [&](int64_t, int64_t b, int64_t e) { fk::collision::least(s, b, e, dd, pp, w); });
}

// The same queries from joint values: each thread computes its configurations' shape poses a
// block at a time (the chain kernel, then the link and shape products in column form, SIMD over
// the block) and answers the block while they are in cache, instead of a pass writing every
// link edge to memory and a second composing them one configuration at a time. The poses are the
// bits of fk_chains + world_poses (scene_block.hpp keeps their arithmetic).
constexpr int64_t POSE_BLOCK = 128;  // the chain kernel's block

struct ChainArgs {
  CF q, P;
  CI64 offsets, chain_q;
};

void scene_poses_block(const fk::SceneChains& s, const double* q, int64_t nb, int64_t dof, double* work, double* soa,
                       double* out) {
  (use_avx2 ? fk::avx2::scene_poses_block : fk::base::scene_poses_block)(s, q, nb, dof, work, soa, out);
}

// fn(scene, world poses of the block in column form (soa) and as rows (nb, g, 16; null when
// rows is false), first configuration, nb) for blocks of [0, n) on threads.
template <class Fn>
void per_pose_block(const ChainArgs& ch, const CollisionArgs& ca, int threads, Fn fn, bool rows = true) {
  const int64_t n = dim(ch.q, 0), dof = dim(ch.q, 1);
  const fk::collision::Scene sc = ca.scene(0);
  const fk::SceneChains plan{ch.P.data(),  ch.offsets.data(), ch.chain_q.data(), sc.frame_parent, sc.f,
                             sc.frame_of, sc.left,           sc.right,           sc.g};
  const double* qd = ch.q.data();
  const int64_t work = fk::base::scene_work_doubles(plan, dof);
  nb::gil_scoped_release unlocked;
  split_run(n, 16, threads, [&](int64_t, int64_t s, int64_t e) {  // lanes are independent: any cut
    std::vector<double> scratch(work), soa(fk::base::scene_soa_doubles(sc.g)), poses(rows ? 16 * sc.g * POSE_BLOCK : 0);
    for (int64_t b0 = s; b0 < e; b0 += POSE_BLOCK) {
      const int64_t nb = std::min(POSE_BLOCK, e - b0);
      double* out = rows ? poses.data() : nullptr;
      scene_poses_block(plan, qd + b0 * dof, nb, dof, scratch.data(), soa.data(), out);
      fn(sc, soa.data(), out, b0, nb);
    }
  });
}

void collision_any_q(CF q, CF P, CI64 offsets, CI64 chain_q, CI64 frame_parent, CI64 frame_of, CF left, CF right,
                     CI64 kinds, CF params, CF bound, CI64 pairs, double margin, B hit, int threads) {
  const CollisionArgs ca{q /* frames: not read */, frame_parent, frame_of, left, right, kinds, params, bound, pairs};
  // pairs of two capsules (or spheres) go lane by lane over a block (SIMD); the others one
  // configuration at a time, only where no capsule pair has answered yet
  std::vector<int64_t> lanes, rest;
  const int64_t* pk = pairs.data();
  const int64_t* kd = kinds.data();
  for (int64_t k = 0; k < dim(pairs, 0); ++k) {
    const bool round = kd[pk[2 * k]] <= fk::collision::CAPSULE && kd[pk[2 * k + 1]] <= fk::collision::CAPSULE;
    (round ? lanes : rest).insert((round ? lanes : rest).end(), {pk[2 * k], pk[2 * k + 1]});
  }
  const int64_t nl = static_cast<int64_t>(lanes.size() / 2), nr = static_cast<int64_t>(rest.size() / 2);
  const double *pd = params.data(), *bd = bound.data();
  bool* h = hit.data();
  auto within = use_avx2 ? fk::avx2::capsule_pairs_within : fk::base::capsule_pairs_within;
  auto bounds = use_avx2 ? fk::avx2::sphere_bounds_within : fk::base::sphere_bounds_within;
  const int64_t row = fk::base::pose_row_stride();
  per_pose_block(
      ChainArgs{q, P, offsets, chain_q}, ca, threads,
      [&](fk::collision::Scene sc, const double* soa, const double* T, int64_t b0, int64_t nb) {
        double acc[POSE_BLOCK];
        std::fill(acc, acc + nb, 0.0);
        within(soa, nb, lanes.data(), nl, pd, bd, margin, acc);
        sc.pairs = rest.data();
        sc.p = nr;
        thread_local std::vector<double> near;  // the other pairs' bounding spheres, lane by lane first
        near.resize(nr * row);
        bounds(soa, nb, rest.data(), nr, kd, bd, margin, near.data());
        for (int64_t b = 0; b < nb; ++b) {
          bool any = acc[b] > 0.5;
          for (int64_t k = 0; k < nr && !any; ++k)
            any = near[k * row + b] > 0.5 && fk::collision::pair_within(sc, T + 16 * sc.g * b, k, margin);
          h[b0 + b] = any;
        }
      },
      nr > 0);
}

void collision_distances_q(CF q, CF P, CI64 offsets, CI64 chain_q, CI64 frame_parent, CI64 frame_of, CF left,
                           CF right, CI64 kinds, CF params, CF bound, CI64 pairs, F d, std::optional<F> W,
                           int threads) {
  const CollisionArgs ca{q /* frames: not read */, frame_parent, frame_of, left, right, kinds, params, bound, pairs};
  const int64_t p = dim(pairs, 0);
  double* dd = d.data();
  double* w = W ? W->data() : nullptr;
  per_pose_block(ChainArgs{q, P, offsets, chain_q}, ca, threads,
                 [&](const fk::collision::Scene& sc, const double*, const double* T, int64_t b0, int64_t nb) {
                   fk::collision::distances_at(sc, T, nb, dd + b0 * p, w ? w + 6 * b0 * p : nullptr);
                 });
}

void collision_least_q(CF q, CF P, CI64 offsets, CI64 chain_q, CI64 frame_parent, CI64 frame_of, CF left, CF right,
                       CI64 kinds, CF params, CF bound, CI64 pairs, F d, I64 pair, F W, int threads) {
  const CollisionArgs ca{q /* frames: not read */, frame_parent, frame_of, left, right, kinds, params, bound, pairs};
  double* dd = d.data();
  int64_t* pp = pair.data();
  double* w = W.data();
  per_pose_block(ChainArgs{q, P, offsets, chain_q}, ca, threads,
                 [&](const fk::collision::Scene& sc, const double*, const double* T, int64_t b0, int64_t nb) {
                   fk::collision::least_at(sc, T, nb, dd + b0, pp + b0, w + 6 * b0);
                 });
}

fk::RootArrays root_arrays(I64& I, F& ER) {
  return fk::RootArrays{I.data(), ER.data(), static_cast<int64_t>(I.shape(1))};
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "framekin's compiled core (C++17, built when the package is installed).";
  m.def("isa", [] { return use_avx2 ? "avx2" : "base"; }, "The instruction set the batch kernels run on.");
  m.def("set_isa", [](const std::string& name) {
    if (name == "avx2" && !has_avx2()) throw nb::value_error("this processor has no AVX2");
    if (name != "avx2" && name != "base") throw nb::value_error("isa is 'avx2' or 'base'");
    use_avx2 = name == "avx2";
  }, "Pick the batch kernels' instruction set (for tests: both give the same bits).");
  m.def("fk_batch", &fk_batch, "q"_a.noconvert(), "P"_a.noconvert(), "out"_a.noconvert().none(), "J"_a.noconvert().none(),
        "nt"_a, "threads"_a);
  fk::bind_latency(m);
  m.def("fk_chains", &fk_chains, "q"_a.noconvert(), "P"_a.noconvert(), "offsets"_a.noconvert(), "out"_a.noconvert(),
        "threads"_a);
  m.def("ur_ik", &ur_ik, "rows"_a.noconvert(), "T"_a.noconvert(), "q6"_a.noconvert(), "tol"_a, "Q"_a.noconvert(),
        "V"_a.noconvert(), "threads"_a);
  m.def("collision_distances", &collision_distances, "frames"_a.noconvert(), "frame_parent"_a.noconvert(), "frame_of"_a.noconvert(),
        "left"_a.noconvert(), "right"_a.noconvert(), "kinds"_a.noconvert(), "params"_a.noconvert(),
        "bound"_a.noconvert(), "pairs"_a.noconvert(), "n"_a, "d"_a.noconvert(), "W"_a.noconvert().none(), "threads"_a);
  m.def("collision_any", &collision_any, "frames"_a.noconvert(), "frame_parent"_a.noconvert(), "frame_of"_a.noconvert(), "left"_a.noconvert(),
        "right"_a.noconvert(), "kinds"_a.noconvert(), "params"_a.noconvert(), "bound"_a.noconvert(),
        "pairs"_a.noconvert(), "n"_a, "margin"_a, "hit"_a.noconvert(), "threads"_a);
  m.def("collision_least", &collision_least, "frames"_a.noconvert(), "frame_parent"_a.noconvert(), "frame_of"_a.noconvert(), "left"_a.noconvert(),
        "right"_a.noconvert(), "kinds"_a.noconvert(), "params"_a.noconvert(), "bound"_a.noconvert(),
        "pairs"_a.noconvert(), "n"_a, "d"_a.noconvert(), "pair"_a.noconvert(), "W"_a.noconvert(), "threads"_a);
  m.def("collision_any_q", &collision_any_q, "q"_a.noconvert(), "P"_a.noconvert(), "offsets"_a.noconvert(), "chain_q"_a.noconvert(), "frame_parent"_a.noconvert(),
        "frame_of"_a.noconvert(), "left"_a.noconvert(), "right"_a.noconvert(), "kinds"_a.noconvert(), "params"_a.noconvert(),
        "bound"_a.noconvert(), "pairs"_a.noconvert(), "margin"_a, "hit"_a.noconvert(), "threads"_a);
  m.def("collision_distances_q", &collision_distances_q, "q"_a.noconvert(), "P"_a.noconvert(), "offsets"_a.noconvert(), "chain_q"_a.noconvert(), "frame_parent"_a.noconvert(),
        "frame_of"_a.noconvert(), "left"_a.noconvert(), "right"_a.noconvert(), "kinds"_a.noconvert(), "params"_a.noconvert(),
        "bound"_a.noconvert(), "pairs"_a.noconvert(), "d"_a.noconvert(), "W"_a.noconvert().none(),
        "threads"_a);
  m.def("collision_least_q", &collision_least_q, "q"_a.noconvert(), "P"_a.noconvert(), "offsets"_a.noconvert(), "chain_q"_a.noconvert(), "frame_parent"_a.noconvert(),
        "frame_of"_a.noconvert(), "left"_a.noconvert(), "right"_a.noconvert(), "kinds"_a.noconvert(), "params"_a.noconvert(),
        "bound"_a.noconvert(), "pairs"_a.noconvert(), "d"_a.noconvert(), "pair"_a.noconvert(), "W"_a.noconvert(),
        "threads"_a);
  m.def("lm_runs", &lm_runs);
  m.def("lm_solve_one", &lm_solve_one);
  m.def("pose_error", [](CF T, CF G, F err) { fk::pose_error(T.data(), G.data(), err.data()); });
  m.def("solve_spd", [](F A, CF b, F x) { return fk::solve_spd(A.data(), b.data(), x.data(), dim(b, 0)); });
  m.def("sincos", [](CF v, F c, F s) {
    (use_avx2 ? fk::avx2::sincos_array : fk::base::sincos_array)(v.data(), dim(v, 0), c.data(), s.data());
  });
  // the three-part reduction alone (fmath.hpp's sincos_poly, the C library from SINCOS_BIG on):
  // the reference the tests hold the kernels' two-tier sine and cosine to, bit for bit
  m.def("sincos_precise", [](CF v, F c, F s) {
    (use_avx2 ? fk::avx2::sincos_precise_array : fk::base::sincos_precise_array)(v.data(), dim(v, 0), c.data(),
                                                                                   s.data());
  });
  m.def("atan2", [](CF y, CF x, F out) {
    (use_avx2 ? fk::avx2::atan2_array : fk::base::atan2_array)(y.data(), x.data(), dim(y, 0), out.data());
  });
  m.def("root_lookup", [](int64_t t, int64_t s, I64 I, F ER, F out) {
    fk::root_lookup(root_arrays(I, ER), t, s, out.data());
  }, "t"_a, "s"_a, "I"_a.noconvert(), "ER"_a.noconvert(), "out"_a.noconvert());
  m.def("root_pose", [](int64_t i, I64 I, F ER, F out) { fk::root_pose(root_arrays(I, ER), i, out.data()); },
        "i"_a, "I"_a.noconvert(), "ER"_a.noconvert(), "out"_a.noconvert());
  m.def("root_set_checked",
        [](int64_t i, nb::ndarray<const double, nb::ndim<2>, nb::device::cpu> P, I64 I, F ER, double tol) {
          if (P.shape(0) != 4 || P.shape(1) != 4) return false;
          return fk::root_set_checked(root_arrays(I, ER), i, P.data(), P.stride(0), P.stride(1), tol);
        },
        "i"_a, "P"_a.noconvert(), "I"_a.noconvert(), "ER"_a.noconvert(), "tol"_a);
  m.def("buffer_lookup_sorted",
        [](CF times, CI64 order, CI64 kinds, CI64 args, CF statics, CF stamps, CF values, CI64 offsets, int64_t n_source,
           F out) {
          const fk::BufferOps ops{kinds.data(), args.data(), static_cast<int64_t>(kinds.shape(0)), n_source,
                                  statics.data(), stamps.data(), values.data(), offsets.data(),
                                  static_cast<int64_t>(offsets.shape(0)) - 1};
          const double* t = times.data();
          const int64_t* o = order.data();
          const int64_t n = static_cast<int64_t>(times.shape(0));
          double* od = out.data();
          nb::gil_scoped_release unlocked;
          fk::buffer_lookup_sorted(ops, t, o, n, od);
        });
}
