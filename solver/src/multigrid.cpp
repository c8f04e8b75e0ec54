#include "multigrid.hpp"

#include <fmt/format.h>

#include <array>
#include <utility>

#include "cellfield/io/error.hpp"

namespace cellfield::solver {

int PatchMultigrid::coarsest(int L) {
  int n = L;
  while (n % 2 == 0 && n / 2 >= 4) n /= 2;
  return n;
}

PatchMultigrid::PatchMultigrid(int L, double h, double kappa, int fine_sweeps, int coarse_sweeps)
    : kappa_(kappa), fine_(fine_sweeps), coarse_(coarse_sweeps) {
  if (!supports(L))
    throw Error(fmt::format("internal: multigrid on a {}-point patch (coarsest grid {} > {})", L, coarsest(L),
                            kMaxCoarsest),
                ExitCode::internal);
  for (int n = L, last = coarsest(L);; n /= 2, h *= 2) {
    n_.push_back(n);
    h_.push_back(h);
    if (n == last) break;
  }
}

namespace {

using Real = PatchMultigrid::Real;
using Array = PatchMultigrid::Array;

// Full weighting of the fine field f (n x n) onto the even points (n/2 x n/2).
void restrict_full(const Array& f, int n, Array& c) {
  const int nc = n / 2;
  c.resize(Eigen::Index(nc) * nc);
  for (int B = 0; B < nc; ++B) {
    const int b = 2 * B, bm = (b + n - 1) % n, bp = (b + 1) % n;
    const Real* r0 = f.data() + std::size_t(b) * n;
    const Real* rm = f.data() + std::size_t(bm) * n;
    const Real* rp = f.data() + std::size_t(bp) * n;
    Real* out = c.data() + std::size_t(B) * nc;
    auto point = [&](int A, int am, int ap) {
      const int a = 2 * A;
      out[A] = (4.0f * r0[a] + 2.0f * (r0[am] + r0[ap] + rm[a] + rp[a]) + rm[am] + rm[ap] + rp[am] + rp[ap]) * 0.0625f;
    };
    point(0, n - 1, 1);
    Real* __restrict o = out;
#pragma omp simd
    for (int A = 1; A < nc; ++A) {
      const int a = 2 * A;
      o[A] = (4.0f * r0[a] + 2.0f * (r0[a - 1] + r0[a + 1] + rm[a] + rp[a]) + rm[a - 1] + rm[a + 1] + rp[a - 1] +
              rp[a + 1]) *
             0.0625f;
    }
  }
}

// f += bilinear interpolation of the coarse field e (nc x nc) onto 2nc x 2nc.
void prolong_add(const Array& e, int nc, Array& f) {
  const int n = 2 * nc;
  for (int B = 0; B < nc; ++B) {
    const int Bp = B + 1 == nc ? 0 : B + 1;
    Real* f0 = f.data() + std::size_t(2 * B) * n;
    Real* f1 = f0 + n;
    const Real* e0 = e.data() + std::size_t(B) * nc;
    const Real* e1 = e.data() + std::size_t(Bp) * nc;
    auto point = [&](int A, int Ap) {
      f0[2 * A] += e0[A];
      f0[2 * A + 1] += 0.5f * (e0[A] + e0[Ap]);
      f1[2 * A] += 0.5f * (e0[A] + e1[A]);
      f1[2 * A + 1] += 0.25f * (e0[A] + e0[Ap] + e1[A] + e1[Ap]);
    };
    for (int A = 0; A + 1 < nc; ++A) point(A, A + 1);
    point(nc - 1, 0);
  }
}

// Row k of the periodic 5-point Laplacian on an n x n grid: (point, weight).
std::array<std::pair<int, double>, 5> lap_row(int k, int n, double iH2) {
  const int b = k / n, x = k % n;
  return {{{k, -4.0 * iH2},
           {b * n + (x + n - 1) % n, iH2},
           {b * n + (x + 1) % n, iH2},
           {((b + n - 1) % n) * n + x, iH2},
           {((b + 1) % n) * n + x, iH2}}};
}

inline double nb_sum(const double* u, int n, int b, int a) {
  const int bm = b == 0 ? n - 1 : b - 1, bp = b == n - 1 ? 0 : b + 1;
  const int am = a == 0 ? n - 1 : a - 1, ap = a == n - 1 ? 0 : a + 1;
  return u[b * n + am] + u[b * n + ap] + u[bm * n + a] + u[bp * n + a];
}

}  // namespace

void PatchMultigrid::setup(const Field& a, double te, Operator& op) const {
  const int nl = int(n_.size());
  op.te = te;
  op.a.resize(nl);
  op.inv_det.resize(nl);
  op.a[0] = a.cast<Real>();
  for (int l = 1; l < nl; ++l) restrict_full(op.a[l - 1], n_[l - 1], op.a[l]);
  for (int l = 0; l < nl; ++l) {
    const double q = 4.0 / (h_[l] * h_[l]);
    op.inv_det[l] = (1.0 / (1.0 + te * q * (op.a[l].cast<double>() + kappa_ * q))).cast<Real>();
  }
  // The coarsest grid's matrix. With m eliminated (m = r2 + a d - kappa Lap d)
  // the pair (E1, E2) becomes one equation for d,
  //   d - te Lap (a d - kappa Lap d) = r1 + te Lap r2,
  // an n^2 x n^2 system (a 13-point stencil) instead of the 2 n^2 x 2 n^2 one
  // of (d, m): an eighth of the factorisation's work, a quarter of its memory.
  const int n = n_.back(), N = n * n;
  const double iH2 = 1.0 / (h_.back() * h_.back());
  const Eigen::ArrayXd ac = op.a.back().cast<double>();
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(N, N);
  for (int k = 0; k < N; ++k)
    for (const auto& [j, wkj] : lap_row(k, n, iH2)) {
      M(k, j) -= te * wkj * ac[j];
      for (const auto& [q, wjq] : lap_row(j, n, iH2)) M(k, q) += te * kappa_ * wkj * wjq;
    }
  op.coarse.compute(M);
}

void PatchMultigrid::prepare(Workspace& ws) const {
  const int nl = int(n_.size());
  if (int(ws.d.size()) == nl && ws.d[0].size() == Eigen::Index(n_[0]) * n_[0]) return;
  for (auto* v : {&ws.d, &ws.m, &ws.r1, &ws.r2, &ws.e1, &ws.e2}) {
    v->resize(nl);
    for (int l = 0; l < nl; ++l) (*v)[l].setZero(Eigen::Index(n_[l]) * n_[l]);
  }
}

void PatchMultigrid::smooth(const Operator& op, int l, Workspace& ws, int sweeps) const {
  const int n = n_[l];
  const double H2 = h_[l] * h_[l], q = 4.0 / H2, te = op.te;
  const Real cm = Real(te / H2), cd = Real(kappa_ / H2), kq = Real(kappa_ * q), tq = Real(te * q);
  const Real* a = op.a[l].data();
  const Real* id = op.inv_det[l].data();
  const Real* r1 = ws.r1[l].data();
  const Real* r2 = ws.r2[l].data();
  Real* d = ws.d[l].data();
  Real* m = ws.m[l].data();
  // The points of one colour depend only on those of the other, so a row's
  // points of the colour are updated in one loop (stride 2, vectorised), then
  // the edge point, whose neighbours wrap around.
  auto row = [&](int b, int colour) {
    const std::size_t r0 = std::size_t(b) * n, rm = std::size_t(b == 0 ? n - 1 : b - 1) * n,
                      rp = std::size_t(b == n - 1 ? 0 : b + 1) * n;
    Real *d0 = d + r0, *m0 = m + r0;
    const Real *dm = d + rm, *dp = d + rp, *mm = m + rm, *mp = m + rp;
    const Real *a0 = a + r0, *i0 = id + r0, *s1 = r1 + r0, *s2 = r2 + r0;
    auto update = [&](int x, int xm, int xp) {
      const Real sm = m0[xm] + m0[xp] + mm[x] + mp[x];
      const Real sd = d0[xm] + d0[xp] + dm[x] + dp[x];
      const Real b1 = s1[x] + cm * sm, b2 = s2[x] - cd * sd;
      const Real dk = (b1 - tq * b2) * i0[x];
      d0[x] = dk;
      m0[x] = b2 + (a0[x] + kq) * dk;
    };
    const int x0 = (b + colour) & 1;
#pragma omp simd
    for (int x = x0 == 0 ? 2 : 1; x < n - 1; x += 2) update(x, x - 1, x + 1);
    if (x0 == 0)
      update(0, n - 1, 1);
    else
      update(n - 1, n - 2, 0);
  };
  // One pass over the rows per sweep: row b's first colour, then row b - 1's
  // second, whose neighbours of the first colour (rows b - 2 to b) are done;
  // rows n - 1 and 0 of the second colour last (row 0's neighbour n - 1 wraps).
  // The same updates from the same values as two passes, one per colour (n is
  // even on every smoothed level), with each row read while in cache.
  for (int s = 0; s < sweeps; ++s) {
    row(0, 0);
    row(1, 0);
    for (int b = 2; b < n; ++b) {
      row(b, 0);
      row(b - 1, 1);
    }
    row(n - 1, 1);
    row(0, 1);
  }
}

void PatchMultigrid::residual(const Operator& op, int l, Workspace& ws) const {
  const int n = n_[l];
  const Real iH2 = Real(1.0 / (h_[l] * h_[l])), te = Real(op.te), kappa = Real(kappa_);
  const Real* a = op.a[l].data();
  const Real* d = ws.d[l].data();
  const Real* m = ws.m[l].data();
  const Real* r1 = ws.r1[l].data();
  const Real* r2 = ws.r2[l].data();
  Real* e1 = ws.e1[l].data();
  Real* e2 = ws.e2[l].data();
  for (int b = 0; b < n; ++b) {
    const std::size_t r0 = std::size_t(b) * n, rm = std::size_t(b == 0 ? n - 1 : b - 1) * n,
                      rp = std::size_t(b == n - 1 ? 0 : b + 1) * n;
    auto point = [&](int x, int xm, int xp) {
      const std::size_t k = r0 + x;
      const Real lm = (m[r0 + xm] + m[r0 + xp] + m[rm + x] + m[rp + x] - 4.0f * m[k]) * iH2;
      const Real ld = (d[r0 + xm] + d[r0 + xp] + d[rm + x] + d[rp + x] - 4.0f * d[k]) * iH2;
      e1[k] = r1[k] - (d[k] - te * lm);
      e2[k] = r2[k] - (m[k] - a[k] * d[k] + kappa * ld);
    };
    point(0, n - 1, 1);
#pragma omp simd
    for (int x = 1; x < n - 1; ++x) point(x, x - 1, x + 1);
    point(n - 1, n - 2, 0);
  }
}

void PatchMultigrid::cycle(const Operator& op, int l, Workspace& ws) const {
  const int nl = int(n_.size());
  if (l == nl - 1) {
    const int N = n_[l] * n_[l];
    // The reduced system of setup(): d from r1 + te Lap r2, then m.
    const int n = n_[l];
    const double iH2 = 1.0 / (h_[l] * h_[l]), te = op.te;
    const Real *r1 = ws.r1[l].data(), *r2 = ws.r2[l].data(), *a = op.a[l].data();
    Eigen::VectorXd rhs(N);
    for (int k = 0; k < N; ++k) {
      double lr = 0;
      for (const auto& [j, w] : lap_row(k, n, iH2)) lr += w * r2[j];
      rhs[k] = r1[k] + te * lr;
    }
    const Eigen::VectorXd x = op.coarse.solve(rhs);
    for (int k = 0; k < N; ++k) {
      double ld = 0;
      for (const auto& [j, w] : lap_row(k, n, iH2)) ld += w * x[j];
      ws.d[l][k] = Real(x[k]);
      ws.m[l][k] = Real(r2[k] + a[k] * x[k] - kappa_ * ld);
    }
    return;
  }
  ws.d[l].setZero();
  ws.m[l].setZero();
  smooth(op, l, ws, l == 0 ? fine_ : coarse_);
  residual(op, l, ws);
  restrict_full(ws.e1[l], n_[l], ws.r1[l + 1]);
  restrict_full(ws.e2[l], n_[l], ws.r2[l + 1]);
  cycle(op, l + 1, ws);
  prolong_add(ws.d[l + 1], n_[l + 1], ws.d[l]);
  prolong_add(ws.m[l + 1], n_[l + 1], ws.m[l]);
  smooth(op, l, ws, l == 0 ? fine_ : coarse_);
}

void PatchMultigrid::vcycle(const Operator& op, const Field& r, Field& d, Workspace& ws) const {
  prepare(ws);
  ws.r1[0] = r.cast<Real>();
  ws.r2[0].setZero();
  cycle(op, 0, ws);
  d = ws.d[0].cast<double>();
}

void PatchMultigrid::apply(const Field& a, double te, const Field& d, Field& out) const {
  const int n = n_[0];
  const double H2 = h_[0] * h_[0];
  Field m(d.size());
  for (int b = 0; b < n; ++b)
    for (int x = 0; x < n; ++x) {
      const int k = b * n + x;
      m[k] = a[k] * d[k] - kappa_ * (nb_sum(d.data(), n, b, x) - 4.0 * d[k]) / H2;
    }
  out.resize(d.size());
  for (int b = 0; b < n; ++b)
    for (int x = 0; x < n; ++x) {
      const int k = b * n + x;
      out[k] = d[k] - te * (nb_sum(m.data(), n, b, x) - 4.0 * m[k]) / H2;
    }
}

}  // namespace cellfield::solver
