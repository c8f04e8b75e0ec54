// Diagnostic of the implicit step's fixed-point iteration: the largest
// eigenvalues of the linearised map at a converged step, by Arnoldi's method
// with finite differences (docs/numerics.md, "The spectrum of the map").
#include <fmt/format.h>
#include <omp.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <random>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/simulation.hpp"
#include "implicit_pack.hpp"

namespace cellfield::solver {

namespace {

using Vec = std::vector<Field>;  // one packed vector per cell

double dot(const Vec& a, const Vec& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] * b[i]).sum();
  return s;
}

void axpy(double alpha, const Vec& x, Vec& y) {
  for (std::size_t i = 0; i < x.size(); ++i) y[i] += alpha * x[i];
}

double max_abs(const Vec& a) {
  double m = 0;
  for (const auto& f : a) m = std::max(m, f.abs().maxCoeff());
  return m;
}

// Minimum image of a displacement on a periodic axis of length len (len <= 0: not periodic).
double wrap(double d, double len) { return len > 0 ? d - len * std::round(d / len) : d; }

}  // namespace

Simulation::MapSpectrum Simulation::map_spectrum(double tau, int kdim, int n_modes, bool stiffness_at_solution) {
  if (cfg_.scheme != Scheme::Implicit || comm_->size() != 1)
    throw Error("map_spectrum: needs numerics.scheme = \"implicit\" and one process", ExitCode::usage);
  if (kdim < 2 || n_modes < 1) throw Error("map_spectrum: krylov dimension >= 2 and modes >= 1", ExitCode::usage);
  MapSpectrum out;
  out.te = implicit_te(tau);
  const ImplicitOptions saved = cfg_.implicit;
  const StepStats saved_stats = stats_;
  // One try with modified controls; a converged try is undone here (a failed
  // one undoes itself). Returns its iterations, -1 if it did not converge.
  auto count = [&](const ImplicitOptions& o, bool keep) {
    cfg_.implicit = o;
    std::string failure;
    double error = 0;
    int its = 0;
    const bool ok = implicit_try(tau, false, failure, error, its);
    cfg_.implicit = saved;
    if (ok && !keep) implicit_reject();
    return ok ? its : -1;
  };
  out.iterations_default = count(saved, false);
  ImplicitOptions plain = saved;
  plain.anderson_depth = 0;
  plain.stall_exit = false;
  plain.max_iterations = 400;
  out.iterations_plain = count(plain, false);
  ImplicitOptions tight = saved;
  tight.iteration_tol = 1e-10;
  tight.max_iterations = 3000;
  tight.freeze = 0;
  tight.stall_exit = false;
  out.iterations_tight = count(tight, true);
  if (out.iterations_tight < 0)
    throw Error(fmt::format("map_spectrum: the try of tau = {:.3g} did not converge to 1e-10", tau), ExitCode::runtime);

  // The converged state U*, left by the try (not accepted); the multigrid
  // operators stay those set up at its predictor, as in every map of the try.
  const int n = n_local();
  std::vector<int> nf(n);
  Vec ustar(n), gstar(n);
  for (int i = 0; i < n; ++i) {
    nf[i] = int(cells_[i].fields.size());
    pack(cells_[i], nf[i], ustar[i]);
  }
  auto apply = [&](const Vec& x, Vec& gx) {
    for (int i = 0; i < n; ++i) {
      unpack(x[i], nf[i], cells_[i]);
      work_[i].own_stale = true;
    }
    // The map as the try applies it (numerics.cell_sweep).
    map_sweep(out.te, false);
    gx.resize(n);
    for (int i = 0; i < n; ++i) gx[i] = work_[i].g;
  };
  if (multigrid_ && stiffness_at_solution) multigrid_stale_ = true;
  apply(ustar, gstar);
  multigrid_stale_ = false;
  {
    double r = 0;
    for (int i = 0; i < n; ++i) r = std::max(r, (gstar[i] - ustar[i]).abs().maxCoeff());
    out.fixed_point_residual = r;
  }

  // Arnoldi with modified Gram-Schmidt (twice), E v = (G(U* + s v) - G(U*)) / s
  // with s v at most 1e-5 at any point.
  std::vector<Vec> V;
  V.reserve(kdim + 1);
  {
    std::mt19937_64 rng(20261223);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Vec v0(n);
    for (int i = 0; i < n; ++i) {
      v0[i].resize(ustar[i].size());
      for (Eigen::Index q = 0; q < v0[i].size(); ++q) v0[i][q] = u(rng);
    }
    const double nr = std::sqrt(dot(v0, v0));
    for (auto& f : v0) f /= nr;
    V.push_back(std::move(v0));
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kdim + 1, kdim);
  int m = 0;
  Vec x(n), gx;
  for (int k = 0; k < kdim; ++k) {
    const double s = 1e-5 / max_abs(V[k]);
    for (int i = 0; i < n; ++i) x[i] = ustar[i] + s * V[k][i];
    apply(x, gx);
    Vec w(n);
    for (int i = 0; i < n; ++i) w[i] = (gx[i] - gstar[i]) / s;
    for (int pass = 0; pass < 2; ++pass)
      for (int j = 0; j <= k; ++j) {
        const double hj = dot(V[j], w);
        H(j, k) += hj;
        axpy(-hj, V[j], w);
      }
    const double nw = std::sqrt(dot(w, w));
    H(k + 1, k) = nw;
    m = k + 1;
    if (nw < 1e-12) break;
    for (auto& f : w) f /= nw;
    V.push_back(std::move(w));
  }
  Eigen::EigenSolver<Eigen::MatrixXd> es(H.topLeftCorner(m, m));
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::MatrixXcd S = es.eigenvectors();
  std::vector<int> order(m);
  for (int k = 0; k < m; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(lam[a]) > std::abs(lam[b]); });

  // The state U* again (its sums, for the peak's neighbours), then the modes.
  apply(ustar, gstar);
  const double h = cfg_.grid.h, lx = cfg_.grid.periodic ? cfg_.grid.nx * h : 0.0,
               ly = cfg_.grid.periodic ? cfg_.grid.ny * h : 0.0;
  std::vector<std::array<double, 2>> com(n);
  for (int i = 0; i < n; ++i) measure_com(i, com[i]);
  for (int r = 0; r < std::min(n_modes, m); ++r) {
    const int k = order[r];
    MapMode mode;
    mode.re = lam[k].real();
    mode.im = lam[k].imag();
    mode.residual = std::abs(H(m, m - 1) * S(m - 1, k)) / S.col(k).norm();
    Vec y(n);
    for (int i = 0; i < n; ++i) y[i] = Field::Zero(ustar[i].size());
    for (int j = 0; j < m; ++j) axpy(S(j, k).real(), V[j], y);
    const double yy = dot(y, y);
    for (int i = 0; i < n; ++i) mode.cells.push_back({cells_[i].id, (y[i] * y[i]).sum() / yy});
    std::sort(mode.cells.begin(), mode.cells.end(), [](auto& a, auto& b) { return a.second > b.second; });
    auto local = [&](int id) {
      for (int i = 0; i < n; ++i)
        if (cells_[i].id == id) return i;
      return 0;
    };
    const int c0 = local(mode.cells[0].first);
    const Eigen::Index LL = cells_[c0].patch.phi.size();
    Eigen::Index q0 = 0;
    y[c0].head(LL).abs().maxCoeff(&q0);
    mode.phi_at_peak = ustar[c0][q0];
    mode.others_B_at_peak = work_[c0].others_B[q0];
    if (n >= 2) {
      const int c1 = local(mode.cells[1].first);
      double nx = wrap(com[c1][0] - com[c0][0], lx), ny = wrap(com[c1][1] - com[c0][1], ly);
      const double nn = std::hypot(nx, ny);
      nx /= nn;
      ny /= nn;
      // The facing half of cell c (sigma = +1: the side toward +n).
      auto shift = [&](int c, double sigma, double& amp, double& expl) {
        const auto& phi = cells_[c].patch.phi;
        const int L = cells_[c].patch.size();
        const auto& pl = cells_[c].patch.placement();
        double yt = 0, tt = 0, yy2 = 0;
        for (int b = 0; b < L; ++b)
          for (int a = 0; a < L; ++a) {
            const double rx = wrap((pl.ox + a) * h - com[c][0], lx), ry = wrap((pl.oy + b) * h - com[c][1], ly);
            if (sigma * (rx * nx + ry * ny) <= 0) continue;
            const int ap = (a + 1) % L, am = (a + L - 1) % L, bp = (b + 1) % L, bm = (b + L - 1) % L;
            const double gxv = (phi[b * L + ap] - phi[b * L + am]) / (2 * h);
            const double gyv = (phi[bp * L + a] - phi[bm * L + a]) / (2 * h);
            const double t = -(nx * gxv + ny * gyv);  // d phi / d(shift along +n)
            const double yv = y[c][b * L + a];
            yt += yv * t;
            tt += t * t;
            yy2 += yv * yv;
          }
        amp = tt > 0 ? yt / tt : 0.0;
        expl = tt > 0 && yy2 > 0 ? yt * yt / (tt * yy2) : 0.0;
      };
      shift(c0, +1.0, mode.shift0, mode.explained0);
      shift(c1, -1.0, mode.shift1, mode.explained1);
      // Correlation at the common grid points.
      const auto &p0 = cells_[c0].patch.placement(), &p1 = cells_[c1].patch.placement();
      const int L0 = cells_[c0].patch.size(), L1 = cells_[c1].patch.size();
      std::vector<double> at0(std::size_t(cfg_.grid.nx) * cfg_.grid.ny, std::nan(""));
      for (int b = 0; b < L0; ++b)
        for (int a = 0; a < L0; ++a)
          at0[std::size_t(p0.global_y(b, cfg_.grid)) * cfg_.grid.nx + p0.global_x(a, cfg_.grid)] = y[c0][b * L0 + a];
      double s01 = 0, s00 = 0, s11 = 0;
      for (int b = 0; b < L1; ++b)
        for (int a = 0; a < L1; ++a) {
          const double v0 = at0[std::size_t(p1.global_y(b, cfg_.grid)) * cfg_.grid.nx + p1.global_x(a, cfg_.grid)];
          if (std::isnan(v0)) continue;
          const double v1 = y[c1][b * L1 + a];
          s01 += v0 * v1;
          s00 += v0 * v0;
          s11 += v1 * v1;
        }
      mode.correlation = s00 > 0 && s11 > 0 ? s01 / std::sqrt(s00 * s11) : 0.0;
      const double ymax = std::max(y[c0].head(LL).abs().maxCoeff(), y[c1].head(LL).abs().maxCoeff());
      for (int c : {c0, c1}) {
        const auto& pl = cells_[c].patch.placement();
        const int L = cells_[c].patch.size();
        for (int b = 0; b < L; ++b)
          for (int a = 0; a < L; ++a)
            if (std::abs(y[c][b * L + a]) > 0.01 * ymax)
              mode.samples.push_back({double(pl.global_x(a, cfg_.grid)), double(pl.global_y(b, cfg_.grid)),
                                      double(cells_[c].id), y[c][b * L + a], ustar[c][b * L + a]});
      }
    }
    {
      std::vector<double> sq;
      for (int i = 0; i < n; ++i)
        for (Eigen::Index q = 0; q < y[i].size(); ++q) sq.push_back(y[i][q] * y[i][q]);
      std::sort(sq.begin(), sq.end(), std::greater<>());
      double acc = 0;
      while (mode.extent < int(sq.size()) && acc < 0.9 * yy) acc += sq[std::size_t(mode.extent++)];
    }
    out.modes.push_back(std::move(mode));
  }
  implicit_reject();  // back to the state before the try
  stats_ = saved_stats;
  return out;
}

}  // namespace cellfield::solver
