// The stabilized and linearized schemes (numerics.scheme = "stabilized" |
// "linearized", docs/numerics.md): the explicit advection of a Lie splitting,
// then one semi-implicit relaxation step per cell.
#include "cellfield/solver/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "central4.hpp"
#include "images.hpp"
#include "kernels.hpp"
#include "linearized_step.hpp"
#include "phase_timer.hpp"

namespace cellfield::solver {

using central4::dx12h;
using central4::dy12h;

void Simulation::advect_cell(int i) {
  // Lie splitting, first part, explicit: phi* = phi^n - tau v0 A(phi^n). The
  // relaxation step then starts from phi* with its energy evaluated at phi*, so
  // the stabilisation damps the relaxation only and neither lags nor slows the
  // advection (docs/numerics.md). Fourth-order central differences: at h = eps
  // the interface spans ~4 points, where second order slowed a cell by ~15 %.
  auto& cell = cells_[i];
  auto& work = work_[i];
  auto& s = scratch_[omp_get_thread_num()];
  const int L = cfg_.patch;
  const double h = cfg_.grid.h, tau = cfg_.tau;
  const CellView view{cell, work, cfg_.grid};
  Field& phi = cell.patch.phi;
  model_->velocity(cell.id, view, work);
  if (work.uniform_velocity) cell.polarity = work.v;
  const double v0 = cfg_.v0;
  if (v0 == 0.0) return;
  const double c = tau * v0 / (12.0 * h);
  const double* p = phi.data();
  s.rhs = phi;
  double* o = s.rhs.data();
  if (work.uniform_velocity) {
    // A = v . grad phi (advective and conservative forms agree: div v = 0).
    const double vx = work.v[0] * c, vy = work.v[1] * c;
    for (int b = 0; b < L; ++b) {
      const double* r = p + b * L;
      const double *u1 = p + io::wrap_index(b + 1, L) * L, *u2 = p + io::wrap_index(b + 2, L) * L;
      const double *d1 = p + io::wrap_index(b - 1, L) * L, *d2 = p + io::wrap_index(b - 2, L) * L;
      double* orow = o + b * L;
      for (int a = 0; a < 2; ++a) orow[a] -= vx * dx12h(p, L, a, b) + vy * (8.0 * (u1[a] - d1[a]) - (u2[a] - d2[a]));
      for (int a = 2; a < L - 2; ++a)
        orow[a] -=
            vx * (8.0 * (r[a + 1] - r[a - 1]) - (r[a + 2] - r[a - 2])) + vy * (8.0 * (u1[a] - d1[a]) - (u2[a] - d2[a]));
      for (int a = L - 2; a < L; ++a)
        orow[a] -= vx * dx12h(p, L, a, b) + vy * (8.0 * (u1[a] - d1[a]) - (u2[a] - d2[a]));
    }
  } else {
    // A varying v: A = 2 div(phit v), phit = (1 + phi)/2 (conservative: the flux
    // form, which keeps int phi exact, the sum of a central difference over the
    // periodic patch vanishing), or v . grad phi as the equation is written
    // (docs/models.md).
    central4::advection12h(phi, work.vx, work.vy, cfg_.advection == AdvectionForm::Conservative, L, s.g, s.lap, s.tmp);
    s.rhs -= c * s.tmp;
    if (cfg_.advection == AdvectionForm::Corrected) {
      // This form changes int phi; give back the difference at the interface,
      // phi* += lambda (1 - phi*^2), lambda chosen so int phi* = int phi^n.
      const double lost = phi.sum() - s.rhs.sum();
      const double weight = (1.0 - s.rhs.square()).max(0.0).sum();
      if (weight > 0) s.rhs += (lost / weight) * (1.0 - s.rhs.square()).max(0.0);
    }
  }
  phi.swap(s.rhs);
}

void Simulation::update_cell(int i, bool passive, std::string& failure) {
  auto& cell = cells_[i];
  auto& work = work_[i];
  auto& s = scratch_[omp_get_thread_num()];
  const int L = cfg_.patch;
  const double h = cfg_.grid.h, tau = cfg_.tau;
  const CellView view{cell, work, cfg_.grid};
  Field& phi = cell.patch.phi;

  s.mu.setZero();
  for (const auto& t : terms_) t->add_explicit_mu(view, s.mu);
  model_->add_mu(view, s.mu);
  if (cfg_.scheme == Scheme::Linearized) {
    // Full mu(phi*) = explicit part + c phi - kappa Lap phi; rhs = tau Lap mu.
    laplacian(phi, L, h, s.lap);
    s.g = s.mu + linear_ * phi - kappa_ * s.lap;
    laplacian(s.g, L, h, s.rhs);
    s.rhs *= tau;
    add_image_source(s.rhs.data(), L, h, cell.image_field, tau);
    // A = convex part of the local Jacobian of mu, summed over the energy
    // terms (double well, interaction, confinement, area).
    s.tmp.setZero(phi.size());
    for (const auto& t : terms_) t->add_local_jacobian(view, s.tmp);
    s.tmp = s.tmp.max(0.0);
    const auto st = solve_linearized(L, h, tau, kappa_, s.tmp, *precond_, omp_get_thread_num(), cfg_.krylov_tol,
                                     cfg_.krylov_max_iter, s.rhs);
    if (!(st.error <= cfg_.krylov_tol * 100)) {
      failure = fmt::format(
          "linearized step: BiCGSTAB did not converge for cell {} at step {} ({} iterations, "
          "relative residual {:.3g}); lower numerics.tau",
          cell.id, step_, st.iterations, st.error);
      return;
    }
    krylov_iterations_[i] = st.iterations;
    s.rhs -= s.rhs.mean();  // the exact solution has zero mean: keep int phi exact
    s.rhs += phi;
  } else {
    // rhs = phi + tau Lap(N(phi) - S phi): stabilised semi-implicit relaxation.
    s.g = s.mu - cfg_.stab * phi;
    // Fused: the right-hand side goes straight into the FFT input buffer.
    double* in = solver_->buffer(omp_get_thread_num());
    add_scaled_laplacian(phi.data(), s.g.data(), L, tau / (h * h), in);
    add_image_source(in, L, h, cell.image_field, tau);
    solver_->solve_buffer(omp_get_thread_num(), s.rhs);
  }

  // Blow-up check before the state changes.
  const double amax = s.rhs.abs().maxCoeff();
  if (!std::isfinite(amax) || amax > 2.0) {
    failure = fmt::format(
        "blow-up at step {} (t = {:.6g}) in cell {}: max |phi| = {:.3g}; "
        "lower numerics.tau or raise numerics.stabilization",
        step_, time(), cell.id, amax);
    return;
  }
  if (!passive) {
    const ModelContext ctx{cfg_.grid, tau, step_, std::uint64_t(cfg_.seed), t_};
    model_->advance(cell.id, cell, view, ctx);
  }
  phi.swap(s.rhs);

  // The cell must stay clear of its patch edge, or the patch is too small.
  double edge = -1.0;
  for (int k = 0; k < L; ++k) edge = std::max({edge, phi[k], phi[(L - 1) * L + k], phi[k * L], phi[k * L + L - 1]});
  if (edge > 0.0) {
    failure = fmt::format(
        "cell {} reached the edge of its {}x{} patch at step {} (t = {:.6g}); "
        "increase numerics.patch_size",
        cell.id, L, L, step_, time());
    return;
  }
  const auto old = cell.com;
  measure_com(i, cell.com);
  if (!std::isfinite(cell.com[0])) {
    failure = fmt::format("cell {} vanished (no phi > 0 left) at step {}", cell.id, step_);
    return;
  }
  cell.velocity = {(cell.com[0] - old[0]) / tau, (cell.com[1] - old[1]) / tau};
  if (cfg_.image_correction) set_image_field(i, passive);
  recentre(i);
}

void Simulation::stabilized_step() {
  const int n = n_local();
  if (model_->n_sum_channels() > 0) assemble_model_sums();
  if (cfg_.v0 != 0.0 || !model_->field_names().empty()) {
    PhaseTimer t(phase_["advect"]);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) advect_cell(i);
    sums_current_ = false;
  }
  ensure_sums();
  std::vector<std::string> fail(n);
  {
    PhaseTimer t(phase_["relax (incl. FFT)"]);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) update_cell(i, false, fail[i]);
  }
  sums_current_ = false;
  if (const auto f = agree_failure(fail); !f.empty()) throw RuntimeFailure(f);
  ++step_;
  t_ = step_ * cfg_.tau;
  migrate();
}

}  // namespace cellfield::solver
