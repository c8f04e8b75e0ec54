// The implicit scheme (numerics.scheme = "implicit", docs/numerics.md, "The
// implicit step"): BDF2 with variable steps (backward Euler for the first step
// after a start), the whole chemical potential, the advection and the model
// fields at the new time, solved to convergence by a fixed-point iteration of
// the stabilised FFT map accelerated by Anderson mixing, with the step size
// chosen from a predictor-corrector estimate of the local error.
#include <fmt/format.h>
#include <omp.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <limits>

#include "central4.hpp"
#include "phase_timer.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/solver/simulation.hpp"
#include "images.hpp"
#include "implicit_pack.hpp"
#include "multigrid.hpp"
#include "patch_sizes.hpp"
#include "spectral_solver.hpp"

namespace cellfield::solver {

namespace {

// Predictor-corrector constant of BDF2: with the quadratic extrapolation of the
// last three accepted states as predictor, the local error of the corrector is
// about 2/11 of the difference (constant steps; the same factor is used for
// variable ones).
constexpr double kMilne = 2.0 / 11.0;

// Anderson mixing's passes go over the points in chunks of this many values,
// so that a chunk of every difference vector stays in cache while it is used.
constexpr Eigen::Index kChunk = 2048;

}  // namespace

void Simulation::implicit_setup() {
  if (cfg_.implicit.multigrid) multigrid_ = std::make_unique<MultigridData>();
  tau_next_ = cfg_.implicit.adaptive ? cfg_.implicit.tau_start : cfg_.tau;
}

void Simulation::prepare_patch_sizes() {
  std::vector<int> sizes;
  for (const auto& c : cells_) sizes.push_back(c.patch.size());
  if (sizes.empty()) sizes.push_back(cfg_.patch);
  for (int L : sizes) {
    model_->prepare_patch_size(L);
    if (cfg_.scheme != Scheme::Implicit) continue;
    if (!spectral_.count(L)) spectral_[L] = std::make_unique<SpectralSolver>(L, cfg_.grid.h, n_threads_);
    if (multigrid_ && !multigrid_->sizes.count(L))
      multigrid_->sizes.emplace(L, MultigridData::Size{PatchMultigrid(L, cfg_.grid.h, kappa_),
                                                       std::vector<PatchMultigrid::Workspace>(n_threads_)});
  }
}

void Simulation::implicit_map(int i, double te, bool passive, double& residual) {
  auto& cell = cells_[i];
  auto& work = work_[i];
  auto& s = scratch_[omp_get_thread_num()];
  const int L = cell.patch.size(), t = omp_get_thread_num();
  const double h = cfg_.grid.h;
  const int nf = passive ? 0 : int(cell.fields.size());
  const CellView view{cell, work, cfg_.grid};
  const Field& phi = cell.patch.phi;

  const bool advect = !passive && cfg_.v0 != 0.0;
  if (advect || (!passive && nf > 0)) {
    model_->velocity(cell.id, view, work);
    if (work.uniform_velocity) cell.polarity = work.v;
  }
  s.mu.setZero(phi.size());
  for (const auto& term : terms_) term->add_explicit_mu(view, s.mu);
  model_->add_mu(view, s.mu);

  // The advection of a velocity field, at the iterate (conservative: 2
  // div(phit v) = div((1 + phi) v), exact in int phi).
  const bool field_advection = advect && !work.uniform_velocity;
  if (field_advection) {
    advection_term(i, s.lap, s.rhs, s.adv);
  }
  if (multigrid_) {
    // U_new = U + M R(U): R = base - U + te Lap5 mu(U) - te v0 v . grad U, M
    // one V-cycle of the linearisation (docs/numerics.md, "The multigrid
    // preconditioner"); the mean of U_new is set to that of base (exact
    // conservation of int phi).
    auto& mgs = multigrid_->sizes.at(L);
    const PatchMultigrid& mg = mgs.mg;
    PatchMultigrid::Workspace& ws = mgs.ws[t];
    if (multigrid_stale_) {
      // (Sized here: Anderson mixing leaves the thread's s.tmp as long as phi
      // and the model fields together.)
      s.tmp.setZero(phi.size());
      // The cell's own stiffness: every term's local Jacobian, the other
      // cells held fixed (their coupling is left to the outer iteration),
      // floored at half the double well's most negative value, -1/(2 eps Ca)
      // (with the full negative stiffness a start from crossed interfaces took
      // five times the iterations; docs/numerics.md).
      for (const auto& term : terms_) term->add_local_jacobian(view, s.tmp);
      s.tmp = s.tmp.max(-0.25 * linear_);
      auto& op = multigrid_->ops[i];
      mg.setup(s.tmp, te, op);
      // A rank-one part c g g^T of d mu / d phi (the area constraint) enters J
      // as u v^T with u = -te c Lap5 g, v = g: Sherman-Morrison with M.
      op.rank_one = false;
      double coef = 0;
      for (const auto& term : terms_)
        if (!op.rank_one && term->rank_one_jacobian(view, op.v, coef) && coef > 0) {
          laplacian(op.v, L, h, s.lap);
          s.g = (-te * coef) * s.lap;
          mg.vcycle(op, s.g, op.z, ws);
          op.beta = 1.0 + (op.v * op.z).sum();
          op.rank_one = std::isfinite(op.beta) && std::abs(op.beta) > 1e-12;
        }
    }
    // g = mu + linear phi - kappa Lap5 phi (the whole chemical potential), then
    // R = base - phi + te Lap5 g.
    s.g.resize(phi.size());
    s.rhs.resize(phi.size());
    axpby_laplacian(s.mu.data(), 1.0, phi.data(), linear_, phi.data(), -kappa_, L, h, s.g.data());
    axpby_laplacian(work.base.data(), 1.0, phi.data(), -1.0, s.g.data(), te, L, h, s.rhs.data());
    add_image_source(s.rhs.data(), L, h, cell.image_field, te);
    if (field_advection) {
      s.rhs -= (te * cfg_.v0) * s.adv;
    } else if (advect) {
      const double kx = te * cfg_.v0 * work.v[0] / (12.0 * h), ky = te * cfg_.v0 * work.v[1] / (12.0 * h);
      central4::subtract_uniform_advection12h(phi, kx, ky, L, s.rhs);
    }
    const auto& op = multigrid_->ops[i];
    mg.vcycle(op, s.rhs, s.tmp, ws);
    // The correction d = M R (with the rank-one part, Sherman-Morrison), the
    // new iterate phi + d + c with c setting its mean to base's, its residual
    // g - phi and that residual's largest value: two passes.
    const Eigen::Index LL = phi.size();
    const double* __restrict d = s.tmp.data();
    const double* __restrict ph = phi.data();
    const double* __restrict z = op.rank_one ? op.z.data() : nullptr;
    const double* __restrict v = op.rank_one ? op.v.data() : nullptr;
    double vd = 0, sd = 0, sz = 0, sp = 0;
    if (v) {
#pragma omp simd reduction(+ : sd, sp, vd, sz)
      for (Eigen::Index q = 0; q < LL; ++q) sd += d[q], sp += ph[q], vd += v[q] * d[q], sz += z[q];
    } else {
#pragma omp simd reduction(+ : sd, sp)
      for (Eigen::Index q = 0; q < LL; ++q) sd += d[q], sp += ph[q];
    }
    const double coef = v ? vd / op.beta : 0.0;
    const double shift = work.base.mean() - (sp + sd - coef * sz) / double(LL);
    work.g.resize(LL * (1 + nf));
    work.f.resize(LL * (1 + nf));
    double r = 0;
    double* __restrict g = work.g.data();
    double* __restrict f = work.f.data();
    if (v) {
#pragma omp simd reduction(max : r)
      for (Eigen::Index q = 0; q < LL; ++q) {
        const double gq = ph[q] + (d[q] - coef * z[q]) + shift, fq = gq - ph[q];
        g[q] = gq;
        f[q] = fq;
        r = std::max(r, std::abs(fq));
      }
    } else {
#pragma omp simd reduction(max : r)
      for (Eigen::Index q = 0; q < LL; ++q) {
        const double gq = ph[q] + d[q] + shift, fq = gq - ph[q];
        g[q] = gq;
        f[q] = fq;
        r = std::max(r, std::abs(fq));
      }
    }
    if (nf > 0) {
      model_->implicit_fields(view, work.field_base, te, work.fields_g);
      for (int q = 0; q < nf; ++q) {
        work.g.segment(LL * (q + 1), LL) = work.fields_g[q];
        work.f.segment(LL * (q + 1), LL) = work.fields_g[q] - cell.fields[q];
      }
      r = std::max(r, work.f.tail(LL * nf).abs().maxCoeff());
    }
    // (std::max skips a NaN, so the finiteness of phi and d is read off the
    // shift, whose sums a NaN or an infinity poisons.)
    residual = std::isfinite(r) && std::isfinite(shift) ? r : std::numeric_limits<double>::infinity();
    return;  // (the FFT map's tail below is not needed)
  } else {
    // Right-hand side base + te Lap5 (N(U) - S U) straight into the FFT buffer.
    const double S = cfg_.implicit.shift;
    s.g = s.mu - S * phi;
    const SpectralSolver& spectral = *spectral_.at(L);
    double* in = spectral.buffer(t);
    add_scaled_laplacian(work.base.data(), s.g.data(), L, te / (h * h), in);
    add_image_source(in, L, h, cell.image_field, te);
    SpectralSolver::Coefficients co;
    co.a1 = te * (S + linear_);
    co.a2 = te * kappa_;
    if (advect && work.uniform_velocity) {
      // A uniform velocity goes into the solve: (1 + ... + te v0 v . D) U.
      co.ax = te * cfg_.v0 * work.v[0];
      co.ay = te * cfg_.v0 * work.v[1];
    } else if (field_advection) {
      // A velocity field stays on the right-hand side, at the iterate.
      const double k = te * cfg_.v0;
      for (Eigen::Index q = 0; q < s.adv.size(); ++q) in[q] -= k * s.adv[q];
    }
    spectral.solve_buffer(t, co, s.rhs);
  }

  const Eigen::Index LL = phi.size();
  work.g.resize(LL * (1 + nf));
  work.g.head(LL) = s.rhs;
  if (nf > 0) {
    model_->implicit_fields(view, work.field_base, te, work.fields_g);
    for (int q = 0; q < nf; ++q) work.g.segment(LL * (q + 1), LL) = work.fields_g[q];
  }
  pack(cell, nf, work.f);
  work.f = work.g - work.f;
  const double r = work.f.abs().maxCoeff();
  residual = std::isfinite(r) ? r : std::numeric_limits<double>::infinity();
}

// Whether a try should be given up before the iteration limit
// (numerics.stall_exit; docs/numerics.md, "Step control"): from the tenth
// iteration on, the contraction per iteration is measured between the lowest
// residual of the last three iterations and that of the three iterations six
// before (Anderson mixing makes single residuals jump); a try whose residual
// would not fall to the tolerance within the limit at that rate is given up.
// The residuals are the same on every process, so is the decision.
bool Simulation::stalled(const std::vector<double>& res) const {
  const auto& im = cfg_.implicit;
  if (!im.stall_exit || !im.adaptive) return false;
  const int k = int(res.size());  // iterations done
  if (k < 10) return false;
  auto low = [&](int last) { return std::min({res[last], res[last - 1], res[last - 2]}); };
  const double now = low(k - 1), then = low(k - 7);
  if (!(now > 0) || !(then > 0)) return false;
  const double rate = std::pow(now / then, 1.0 / 6.0);
  if (rate >= 1.0) return true;
  const double needed = std::log(im.iteration_tol / now) / std::log(rate);
  return k + needed > im.max_iterations;
}

void Simulation::anderson_mix(int iteration) {
  const int n = n_local(), m = cfg_.implicit.anderson_depth;
  using Sweep = CellWork::Sweep;
  if (m == 0) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i)
      if (work_[i].sweep != Sweep::Frozen)
        unpack(work_[i].g, int((work_[i].g.size() / cells_[i].patch.phi.size()) - 1), cells_[i]);
    return;
  }
  // New differences, then the per-cell Gram matrices of the residual
  // differences: only the new column's products are computed, the others are
  // kept from the iterations before (the same numbers as recomputing them).
  if (iteration > 0) anderson_k_ = std::min(anderson_k_ + 1, m);
  std::vector<Eigen::MatrixXd> gram(n);
  std::vector<Eigen::VectorXd> rhs(n);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    auto& w = work_[i];
    if (w.gram.rows() != m) w.gram.setZero(m, m);
    if (int(w.void_diff.size()) != m) w.void_diff.assign(m, 0);
    // A cell held fixed (numerics.freeze_tol) has no new difference, nor has one
    // mapped again after being held (its last f and g are stale): the ring
    // position is void, a zero column.
    const bool no_diff = w.sweep != Sweep::Active;
    bool new_diff = false;
    int col = 0;
    if (iteration > 0) {
      if (int(w.dF.size()) < m) w.dF.resize(m), w.dG.resize(m);
      col = w.next_diff;
      w.next_diff = (col + 1) % m;
      w.n_diff = std::min(w.n_diff + 1, m);
      w.void_diff[col] = no_diff;
      if (no_diff) {
        w.gram.row(col).setZero();
        w.gram.col(col).setZero();
      } else {
        new_diff = true;
        w.dF[col].resize(w.f.size());
        w.dG[col].resize(w.g.size());
      }
    }
    // This iteration's residual (a cell held fixed keeps its last one).
    const Field& f_now = w.sweep != Sweep::Frozen ? w.f : w.f_last;
    const int k = w.n_diff;
    rhs[i].resize(k);
    // One pass over the points in chunks that stay in cache: the new
    // differences, the new column's products with every difference held, and
    // every difference's product with the residual (only the new column's
    // products are computed, the others are kept from the iterations before).
    Eigen::VectorXd gacc = Eigen::VectorXd::Zero(k), racc = Eigen::VectorXd::Zero(k);
    const Eigen::Index len = f_now.size();
    for (Eigen::Index p0 = 0; p0 < len; p0 += kChunk) {
      const Eigen::Index c = std::min(kChunk, len - p0);
      if (new_diff) {
        w.dF[col].segment(p0, c) = w.f.segment(p0, c) - w.f_last.segment(p0, c);
        w.dG[col].segment(p0, c) = w.g.segment(p0, c) - w.g_last.segment(p0, c);
      }
      for (int b = 0; b < k; ++b) {
        if (w.void_diff[b]) continue;
        const auto db = w.dF[b].segment(p0, c).matrix();
        if (new_diff) gacc[b] += w.dF[col].segment(p0, c).matrix().dot(db);
        racc[b] += db.dot(f_now.segment(p0, c).matrix());
      }
    }
    if (new_diff)
      for (int b = 0; b < k; ++b) w.gram(col, b) = w.gram(b, col) = w.void_diff[b] ? 0.0 : gacc[b];
    // This iteration's f and g become the last ones (the map rewrites both).
    if (w.sweep != Sweep::Frozen) {
      w.f_last.swap(w.f);
      w.g_last.swap(w.g);
    }
    if (w.sweep == Sweep::Fresh) w.sweep = Sweep::Active;
    gram[i] = w.gram.topLeftCorner(k, k);
    for (int a = 0; a < k; ++a) rhs[i][a] = w.void_diff[a] ? 0.0 : racc[a];
  }
  const int k = anderson_k_;
  auto solve = [](const Eigen::MatrixXd& G, const Eigen::VectorXd& b) -> Eigen::VectorXd {
    if (G.rows() == 0) return Eigen::VectorXd();
    Eigen::VectorXd gamma = G.completeOrthogonalDecomposition().solve(b);
    if (!gamma.allFinite()) gamma.setZero();
    return gamma;
  };
  std::vector<Eigen::VectorXd> gamma(n);
  if (cfg_.implicit.anderson_global) {
    // One least-squares problem for all cells of all processes: the sums of
    // the cells' Gram matrices, exact (the same for any split of the cells).
    const int ne = k * (k + 1) / 2 + k;
    std::vector<double> parts(std::size_t(n) * ne);
    for (int i = 0; i < n; ++i) {
      double* p = parts.data() + std::size_t(i) * ne;
      for (int a = 0; a < k; ++a) {
        *p++ = rhs[i][a];
        for (int b = 0; b <= a; ++b) *p++ = gram[i](a, b);
      }
    }
    std::vector<double> tot;
    {
      PhaseTimer t(phase_["reductions"]);
      tot = exact_sums(*comm_, parts.data(), n, ne, n_cells());
    }
    Eigen::MatrixXd G(k, k);
    Eigen::VectorXd b(k);
    const double* p = tot.data();
    for (int a = 0; a < k; ++a) {
      b[a] = *p++;
      for (int c = 0; c <= a; ++c) G(a, c) = G(c, a) = *p++;
    }
    const Eigen::VectorXd g = solve(G, b);
    for (int i = 0; i < n; ++i) gamma[i] = g;
  } else {
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) gamma[i] = solve(gram[i], rhs[i]);
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    auto& w = work_[i];
    if (w.sweep == Sweep::Frozen) continue;
    // The mixed iterate g_last - sum gamma_a dG_a, written straight into phi
    // and the fields, chunk by chunk.
    auto& cell = cells_[i];
    const Eigen::Index LL = cell.patch.phi.size();
    const int nf = int(w.g_last.size() / LL) - 1;
    for (int q = 0; q <= nf; ++q) {
      Field& out = q == 0 ? cell.patch.phi : cell.fields[q - 1];
      out.resize(LL);
      for (Eigen::Index p0 = 0; p0 < LL; p0 += kChunk) {
        const Eigen::Index c = std::min(kChunk, LL - p0), o = q * LL + p0;
        auto seg = out.segment(p0, c);
        seg = w.g_last.segment(o, c);
        for (int a = 0; a < w.n_diff; ++a)
          if (!w.void_diff[a]) seg -= gamma[i][a] * w.dG[a].segment(o, c);
      }
    }
  }
}

void Simulation::colour_cells() {
  // Each cell's box: the points of its patch where phi > -0.9 (the cell and
  // its interface), in unwrapped grid indices; two cells touch where their
  // boxes overlap (periodically, on a periodic grid).
  const int n = n_local();
  std::vector<int> mine(std::size_t(n) * 5);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const auto& c = cells_[i];
    const int L = c.patch.size();
    const auto pl = c.patch.placement();
    int x0 = L, x1 = -1, y0 = L, y1 = -1;
    const Field& phi = c.patch.phi;
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a)
        if (phi[b * L + a] > -0.9)
          x0 = std::min(x0, a), x1 = std::max(x1, a), y0 = std::min(y0, b), y1 = std::max(y1, b);
    int* p = mine.data() + std::size_t(i) * 5;
    p[0] = c.id;
    p[1] = pl.ox + x0, p[2] = pl.ox + x1, p[3] = pl.oy + y0, p[4] = pl.oy + y1;
  }
  std::vector<char> bytes(mine.size() * sizeof(int));
  std::memcpy(bytes.data(), mine.data(), bytes.size());
  const auto parts = comm_->gather(bytes, 0);
  std::string colours;
  if (comm_->rank() == 0) {
    std::vector<std::array<int, 5>> all;
    for (const auto& part : parts)
      for (std::size_t q = 0; q + 5 * sizeof(int) <= part.size(); q += 5 * sizeof(int)) {
        std::array<int, 5> e;
        std::memcpy(e.data(), part.data() + q, sizeof(e));
        all.push_back(e);
      }
    std::sort(all.begin(), all.end());
    const auto& g = cfg_.grid;
    auto overlap = [&](int a0, int a1, int b0, int b1, int N, bool periodic) {
      for (int k = periodic ? -2 : 0; k <= (periodic ? 2 : 0); ++k)
        if (a0 <= b1 + k * N && b0 + k * N <= a1) return true;
      return false;
    };
    std::vector<int> col(all.size(), 0);
    std::vector<char> used;
    for (std::size_t i = 0; i < all.size(); ++i) {
      used.assign(all.size() + 1, 0);
      for (std::size_t j = 0; j < i; ++j)
        if (all[i][2] >= all[i][1] && all[j][2] >= all[j][1] &&
            overlap(all[i][1], all[i][2], all[j][1], all[j][2], g.nx, g.periodic) &&
            overlap(all[i][3], all[i][4], all[j][3], all[j][4], g.ny, g.periodic))
          used[std::size_t(col[j])] = 1;
      while (used[std::size_t(col[i])]) ++col[i];
    }
    colours.resize(std::size_t(cfg_.n_cells) + 1, char(0));
    int nc = 0;
    for (std::size_t i = 0; i < all.size(); ++i) {
      colours[std::size_t(all[i][0])] = char(col[i]);
      nc = std::max(nc, col[i] + 1);
    }
    colours.back() = char(nc);
  }
  comm_->broadcast(colours, 0);
  n_colours_ = int(colours.back());
  colour_.resize(n);
  for (int i = 0; i < n; ++i) colour_[i] = int(colours[std::size_t(cells_[i].id)]);
}

void Simulation::map_sweep(double te, bool passive) {
  // All cells at once, or colour by colour: the cells of a colour read the
  // sums with the new iterates of the colours before (their map output), so
  // two touching cells never move from the same picture of each other.
  const int n = n_local();
  const int n_sweeps = cfg_.implicit.colored ? n_colours_ : 1;
  for (int col = 0; col < n_sweeps; ++col) {
    sweep_colour_ = n_sweeps > 1 ? col : -1;
    sums_current_ = false;
    ensure_sums();
    if (!passive && model_->n_sum_channels() > 0) assemble_model_sums();
    PhaseTimer t(phase_["implicit map (incl. FFT)"]);
    const bool pass_on = n_sweeps > 1 && col + 1 < n_sweeps;
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i)
      if (work_[i].sweep != CellWork::Sweep::Frozen && (n_sweeps == 1 || colour_[i] == col)) {
        implicit_map(i, te, passive, cell_residual_[i]);
        if (pass_on) {
          unpack(work_[i].g, passive ? 0 : int(cells_[i].fields.size()), cells_[i]);
          work_[i].own_stale = true;
        }
      }
  }
  sweep_colour_ = -1;
}

bool Simulation::implicit_try(double tau, bool passive, std::string& failure, double& error, int& iterations) {
  const int n = n_local();
  anderson_k_ = 0;
  const bool bdf2 = history_ >= 1;
  const double r = bdf2 ? tau / tau_prev_ : 0.0;
  // BDF2 with variable steps: U - base = te F(U).
  const double te = implicit_te(tau);
  const double cn = bdf2 ? (1 + r) * (1 + r) / (1 + 2 * r) : 1.0;
  const double cp = bdf2 ? -r * r / (1 + 2 * r) : 0.0;
  // Predictor: extrapolation of the last accepted states (quadratic with two of
  // them in the history, linear with one).
  double w0 = 1, w1 = 0, w2 = 0;
  if (history_ >= 2) {
    const double a = tau_prev_, b = tau_prev2_, s = tau;
    w0 = (s + a) * (s + a + b) / (a * (a + b));
    w1 = -s * (s + a + b) / (a * b);
    w2 = s * (s + a) / ((a + b) * b);
  } else if (history_ == 1) {
    w0 = 1 + r;
    w1 = -r;
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    auto& c = cells_[i];
    auto& w = work_[i];
    const int nf = passive ? 0 : int(c.fields.size());
    w.phi_n = c.patch.phi;
    w.fields_n = c.fields;
    w.base = bdf2 ? (cn * c.patch.phi + cp * c.phi_prev).eval() : c.patch.phi;
    w.field_base.resize(nf);
    for (int q = 0; q < nf; ++q)
      w.field_base[q] = bdf2 ? (cn * c.fields[q] + cp * c.fields_prev[q]).eval() : c.fields[q];
    w.pred = w0 * c.patch.phi;
    if (w1 != 0) w.pred += w1 * c.phi_prev;
    if (w2 != 0) w.pred += w2 * c.phi_prev2;
    c.patch.phi = w.pred;
    w.n_diff = 0;
    w.next_diff = 0;
    w.void_diff.assign(std::size_t(cfg_.implicit.anderson_depth), 0);
    w.sweep = CellWork::Sweep::Active;
    w.own_stale = true;
  }
  if (cfg_.implicit.colored) colour_cells();
  if (multigrid_) {
    multigrid_->ops.resize(n);
    multigrid_stale_ = true;
  }
  const int max_it = cfg_.implicit.max_iterations;
  using Sweep = CellWork::Sweep;
  const double freeze = cfg_.implicit.freeze * cfg_.implicit.iteration_tol;
  freezing_ = cfg_.implicit.freeze > 0;
  bool converged = false;
  iterations = 0;
  std::vector<double> history;  // the residual of every iteration of this try
  for (int k = 0; k < max_it; ++k) {
    map_sweep(te, passive);
    // (A cell held fixed keeps the residual of its last map.)
    bool any_frozen = false;
    for (int i = 0; i < n; ++i) any_frozen |= work_[i].sweep == Sweep::Frozen;
    for (int i = 0; i < n; ++i) stats_.maps += work_[i].sweep != Sweep::Frozen;
    if (freezing_) any_frozen = global_max(any_frozen ? 1.0 : 0.0) > 0;
    // The operator again at the new iterate every numerics.mg_relinearize
    // iterations (0: once per try, at the predictor).
    multigrid_stale_ = cfg_.implicit.mg_relinearize > 0 && (k + 1) % cfg_.implicit.mg_relinearize == 0;
    iterations = k + 1;
    double res = 0;
    for (double v : cell_residual_) res = std::max(res, v);
    res = global_max(res);
    if (!std::isfinite(res)) break;
    const bool below = res <= cfg_.implicit.iteration_tol;
    if (below && !any_frozen) {
      converged = true;
      break;
    }
    history.push_back(res);
    if (!below && stalled(history)) break;
    if (freezing_ && !below) {
      // Cells whose update is well below the tolerance are held fixed from the
      // next iteration on (their ring of differences becomes void).
      for (int i = 0; i < n; ++i) {
        auto& w = work_[i];
        if (w.sweep == Sweep::Active && cell_residual_[i] < freeze) {
          w.sweep = Sweep::Frozen;
          std::fill(w.void_diff.begin(), w.void_diff.end(), 1);
          w.gram.setZero();
        }
      }
    }
    if (k + 1 < max_it) {
      PhaseTimer t(phase_["anderson"]);
      anderson_mix(k);
    }
    for (int i = 0; i < n; ++i) {
      auto& w = work_[i];
      if (w.sweep != Sweep::Frozen) {
        w.own_stale = true;
      } else if (below) {
        // The others have converged: every cell is mapped again, and the try
        // converges only if all of them meet the tolerance.
        w.sweep = Sweep::Fresh;
      }
    }
  }
  freezing_ = false;
  if (!converged) {
    implicit_reject();
    return false;
  }
  // The last map output is the solution; check it before it is accepted.
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    auto& c = cells_[i];
    auto& w = work_[i];
    const int nf = passive ? 0 : int(c.fields.size());
    unpack(w.g, nf, c);
    const Field& phi = c.patch.phi;
    const double amax = phi.abs().maxCoeff();
    cell_failure_[i].clear();
    cell_error_[i] = std::isfinite(amax) ? (phi - w.pred).abs().maxCoeff() : std::numeric_limits<double>::infinity();
    if (!std::isfinite(amax) || amax > 2.0) {
      cell_error_[i] = std::numeric_limits<double>::infinity();
      continue;
    }
    const int L = c.patch.size();
    double edge = -1.0;
    for (int q = 0; q < L; ++q) edge = std::max({edge, phi[q], phi[(L - 1) * L + q], phi[q * L], phi[q * L + L - 1]});
    if (edge > 0.0)
      cell_failure_[i] = fmt::format(
          "cell {} reached the edge of its {}x{} patch at step {} (t = {:.6g}); "
          "increase numerics.patch_size",
          c.id, L, L, step_, time());
  }
  error = 0;
  for (int i = 0; i < n; ++i) error = std::max(error, cell_error_[i]);
  error = global_max(error);
  failure = agree_failure(cell_failure_);
  error *= history_ >= 2 ? kMilne : 1.0;
  if (!failure.empty() || !std::isfinite(error)) {
    implicit_reject();
    return false;
  }
  return true;
}

bool Simulation::grow_edge_cells() {
  // (implicit_try has undone the try; cell_failure_ names the cells at their edge.)
  const int n = n_local();
  bool at_top = false;
  std::vector<int> grow;
  for (int i = 0; i < n; ++i) {
    if (cell_failure_[i].empty()) continue;
    if (cells_[i].patch.size() >= cfg_.patch) at_top = true;
    grow.push_back(i);
  }
  if (global_max(at_top ? 1.0 : 0.0) > 0) return false;
  for (int i : grow) {
    const int next = next_patch_size(cells_[i].patch.size(), cfg_.implicit.multigrid, cfg_.patch);
    resize_cell(i, next > 0 ? next : cfg_.patch);
    ++cells_grown_;
  }
  sums_current_ = false;
  return true;
}

double Simulation::implicit_te(double tau) const {
  if (history_ < 1) return tau;
  const double r = tau / tau_prev_;
  return tau * (1 + r) / (1 + 2 * r);
}

void Simulation::implicit_reject() {
  const int n = n_local();
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    cells_[i].patch.phi.swap(work_[i].phi_n);
    cells_[i].fields.swap(work_[i].fields_n);
  }
  sums_current_ = false;
}

void Simulation::implicit_accept(double tau, bool passive) {
  const int n = n_local();
  const ModelContext ctx{cfg_.grid, tau, step_, std::uint64_t(cfg_.seed), passive ? 0.0 : t_};
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    auto& c = cells_[i];
    auto& w = work_[i];
    // History: phi^{n-1} -> phi_prev2, phi^n -> phi_prev, fields^n -> fields_prev.
    c.phi_prev2.swap(c.phi_prev);
    c.phi_prev.swap(w.phi_n);
    if (!passive) c.fields_prev.swap(w.fields_n);
    if (!passive) {
      const CellView view{c, w, cfg_.grid};
      model_->finish_step(c.id, c, view, ctx);
    }
    const auto old = c.com;
    measure_com(i, c.com);
    cell_failure_[i].clear();
    if (!std::isfinite(c.com[0])) {
      cell_failure_[i] = fmt::format("cell {} vanished (no phi > 0 left) at step {}", c.id, step_);
      continue;
    }
    c.velocity = {(c.com[0] - old[0]) / tau, (c.com[1] - old[1]) / tau};
    if (cfg_.image_correction) set_image_field(i, passive);
    recentre(i);
  }
  history_ = std::min(history_ + 1, 2);
  tau_prev2_ = tau_prev_;
  tau_prev_ = tau;
  sums_current_ = false;
  if (const auto f = agree_failure(cell_failure_); !f.empty()) throw RuntimeFailure(f);
  if (cfg_.patch_min > 0) fit_cells_between_steps();
  {
    PhaseTimer t(phase_["migration"]);
    migrate();
  }
}

void Simulation::implicit_step(bool passive, double tau_cap) {
  const auto& im = cfg_.implicit;
  double proposal = planned_tau();
  for (;;) {
    const double tau = std::min(proposal, tau_cap);
    const bool landing = tau_cap <= proposal;
    std::string failure;
    double error = 0;
    int its = 0;
    const bool ok = implicit_try(tau, passive, failure, error, its);
    stats_.iterations += its;
    stats_.max_iterations = std::max<long>(stats_.max_iterations, its);
    if (!failure.empty() && cfg_.grow_cells && grow_edge_cells()) {
      // The cells at their edge have larger patches now: the same step again.
      ++stats_.rejected;
      continue;
    }
    if (!failure.empty()) {
      failure_kept_state_ = true;  // implicit_try has undone the try
      failure_patch_edge_ = true;  // (the one failure implicit_try reports by name)
      throw RuntimeFailure(failure);
    }
    const bool too_large = ok && im.adaptive && history_ >= 2 && error > im.error_tol;
    if (!ok || too_large) {
      if (too_large) implicit_reject();  // (a failed try has restored the state itself)
      ++stats_.rejected;
      if (!ok) ++stats_.unconverged;
      failure_kept_state_ = true;  // (read only if one of the throws below is taken)
      if (!im.adaptive)
        throw RuntimeFailure(
            fmt::format("implicit step: the fixed-point iteration did not converge in {} iterations "
                        "at step {} (t = {:.6g}, tau = {:.3g}); lower numerics.tau or set "
                        "numerics.adaptive = true",
                        its, step_, time(), tau));
      proposal = !ok ? 0.5 * tau : tau * std::max(0.2, 0.9 * std::cbrt(im.error_tol / error));
      if (proposal < im.tau_min)
        throw RuntimeFailure(fmt::format(
            "implicit step: no step above numerics.tau_min = {:.3g} is accepted at step {} (t = {:.6g}; last try "
            "tau = {:.3g}: {}); the state at t = {:.6g} is kept",
            im.tau_min, step_, time(), tau,
            !ok ? fmt::format("no convergence in {} iterations or |phi| > 2", its)
                : fmt::format("error estimate {:.3g} > numerics.error_tol", error),
            time()));
      continue;
    }
    const int hist_before = history_;
    implicit_accept(tau, passive);
    if (!passive) {
      t_ += tau;
      ++step_;
    }
    ++stats_.steps;
    stats_.tau_sum += tau;
    stats_.tau_min = stats_.steps == 1 ? tau : std::min(stats_.tau_min, tau);
    stats_.tau_max = std::max(stats_.tau_max, tau);
    if (!im.adaptive) {
      tau_next_ = cfg_.tau;
    } else {
      double fac = hist_before >= 2 ? 0.9 * std::cbrt(im.error_tol / std::max(error, 1e-300)) : 2.0;
      fac = std::clamp(fac, 0.2, 2.0);
      if (its > im.max_iterations / 2) fac = std::min(fac, 1.0);
      double next = tau * fac;
      // A step cut short to land on an output time says nothing against the
      // step planned before.
      if (landing && tau < proposal && fac >= 1.0) next = std::max(next, std::min(proposal, 2.0 * tau));
      tau_next_ = std::min(next, cfg_.tau);
    }
    return;
  }
}

}  // namespace cellfield::solver
