#include "lm.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "kernels.hpp"

namespace fk {

void pose_error(const double* T, const double* G, double* out) {
  for (int i = 0; i < 3; ++i) out[i] = G[4 * i + 3] - T[4 * i + 3];
  double d[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      d[i][j] = (G[4 * i] * T[4 * j] + G[4 * i + 1] * T[4 * j + 1]) + G[4 * i + 2] * T[4 * j + 2];
  const double vx = 0.5 * (d[2][1] - d[1][2]), vy = 0.5 * (d[0][2] - d[2][0]), vz = 0.5 * (d[1][0] - d[0][1]);
  const double s = std::sqrt((vx * vx + vy * vy) + vz * vz);
  const double tr = (d[0][0] + d[1][1]) + d[2][2];
  const double c = 0.5 * (tr - 1.0);
  if (c < -0.99 && s < 0.1) {  // near pi the axis from sin(theta) is inaccurate: Shepperd's quaternion
    int k = 0;
    double best = tr;
    for (int i = 0; i < 3; ++i)
      if (d[i][i] > best) best = d[i][i], k = i + 1;
    double x, y, z, w;
    const double d00 = d[0][0], d11 = d[1][1], d22 = d[2][2];
    const double rad[4] = {1.0 + tr, ((1.0 + d00) - d11) - d22, ((1.0 - d00) + d11) - d22, ((1.0 - d00) - d11) + d22};
    const double r = std::sqrt(rad[k] > 0.0 ? rad[k] : 0.0) * 2.0;
    const double q4 = r / 4.0;
    if (k == 0) {
      x = (d[2][1] - d[1][2]) / r, y = (d[0][2] - d[2][0]) / r, z = (d[1][0] - d[0][1]) / r, w = q4;
    } else if (k == 1) {
      x = q4, y = (d[0][1] + d[1][0]) / r, z = (d[0][2] + d[2][0]) / r, w = (d[2][1] - d[1][2]) / r;
    } else if (k == 2) {
      x = (d[0][1] + d[1][0]) / r, y = q4, z = (d[1][2] + d[2][1]) / r, w = (d[0][2] - d[2][0]) / r;
    } else {
      x = (d[0][2] + d[2][0]) / r, y = (d[1][2] + d[2][1]) / r, z = q4, w = (d[1][0] - d[0][1]) / r;
    }
    if (w < 0.0) x = -x, y = -y, z = -z, w = -w;
    const double n = std::sqrt((x * x + y * y) + z * z);
    const double f = n > 1e-300 ? 2.0 * std::atan2(n, w) / n : 2.0;
    out[3] = x * f, out[4] = y * f, out[5] = z * f;
  } else {
    const double f = s > 0.0 ? std::atan2(s, c) / s : 1.0;
    out[3] = vx * f, out[4] = vy * f, out[5] = vz * f;
  }
}

bool solve_spd(double* A, const double* b, double* x, int64_t n) {
  auto a = [&](int64_t i, int64_t j) -> double& { return A[i * n + j]; };
  for (int64_t j = 0; j < n; ++j) {
    double s = a(j, j);
    for (int64_t k = 0; k < j; ++k) s -= a(j, k) * a(j, k);
    if (!(s > 0.0)) return false;
    a(j, j) = std::sqrt(s);
    for (int64_t i = j + 1; i < n; ++i) {
      double t = a(i, j);
      for (int64_t k = 0; k < j; ++k) t -= a(i, k) * a(j, k);
      a(i, j) = t / a(j, j);
    }
  }
  for (int64_t i = 0; i < n; ++i) {  // L y = b
    double t = b[i];
    for (int64_t k = 0; k < i; ++k) t -= a(i, k) * x[k];
    x[i] = t / a(i, i);
  }
  for (int64_t i = n - 1; i >= 0; --i) {  // L^T x = y
    double t = x[i];
    for (int64_t k = i + 1; k < n; ++k) t -= a(k, i) * x[k];
    x[i] = t / a(i, i);
  }
  return true;
}

namespace {
double sum_sq(const double* e) {
  double c = 0.0;
  for (int i = 0; i < 6; ++i) c += e[i] * e[i];
  return c;
}

void weigh(double* J, double* e, int64_t dof, const double* w) {
  if (w == nullptr) return;
  for (int a = 0; a < 6; ++a) {
    e[a] *= w[a];
    for (int64_t i = 0; i < dof; ++i) J[a * dof + i] *= w[a];
  }
}
}  // namespace

LmResult lm_run(const double* P, int64_t dof, const double* G, double* q, const double* lo, const double* hi,
                const LmOptions& o) {
  std::vector<double> buf(2 * 6 * dof + dof * dof + 3 * dof);
  double *J = buf.data(), *Jn = J + 6 * dof, *A = Jn + 6 * dof, *g = A + dof * dof, *dq = g + dof, *qn = dq + dof;
  double T[16], Tn[16], e[6], en[6];
  if (!base::chain_one(q, dof, P, T, J)) return {INFINITY, false, 0};
  pose_error(T, G, e);
  weigh(J, e, dof, o.w);
  double cost = sum_sq(e), lam = o.lam0;
  int64_t steps = 0;
  for (;;) {
    const double pe = (e[0] * e[0] + e[1] * e[1]) + e[2] * e[2];
    const double re = (e[3] * e[3] + e[4] * e[4]) + e[5] * e[5];
    if (pe <= o.tol2p && re <= o.tol2r) return {cost, true, steps};
    if (lam >= 1e6 || steps == o.max_iter) return {cost, false, steps};
    for (int64_t i = 0; i < dof; ++i) {
      double gi = 0.0;
      for (int a = 0; a < 6; ++a) gi += J[a * dof + i] * e[a];
      g[i] = gi;
      for (int64_t j = 0; j < dof; ++j) {
        double s = 0.0;
        for (int a = 0; a < 6; ++a) s += J[a * dof + i] * J[a * dof + j];
        A[i * dof + j] = s;
      }
      A[i * dof + i] = A[i * dof + i] * (1.0 + lam) + 1e-12;
    }
    if (!solve_spd(A, g, dq, dof)) return {cost, false, steps};
    for (int64_t i = 0; i < dof; ++i) {
      const double v = q[i] + dq[i];
      qn[i] = o.respect ? std::min(std::max(v, lo[i]), hi[i]) : v;
    }
    if (!base::chain_one(qn, dof, P, Tn, Jn)) return {cost, false, steps};
    pose_error(Tn, G, en);
    weigh(Jn, en, dof, o.w);
    const double cn = sum_sq(en);
    ++steps;
    if (cn < cost) {
      std::copy(qn, qn + dof, q);
      std::copy(Jn, Jn + 6 * dof, J);
      std::copy(en, en + 6, e);
      cost = cn;
      lam = std::max(lam / o.factor, 1e-9);
    } else {
      lam = lam * o.factor;
    }
  }
}

}  // namespace fk
