#include <cmath>

#include "builtin.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/solver/rng.hpp"
#include "stencils.hpp"

namespace cellfield::solver::models {

namespace {

// Initial values of a two-component field on a cell (polar P; nematic (q1, q2)):
// "direction": m (cos a, sin a) weight(phi) with a = k theta_i, theta_i the
// cell's direction (init.file column theta, else uniform from the cell's stream);
// "noise": m (N(0,1), N(0,1)) weight(phi) per grid point, seeded per cell and point.
void init_two_fields(int i, CellState& cell, const ModelContext& ctx, const std::string& mode, double m,
                     double angle_factor) {
  // Counters from 2^40 up: disjoint from the step counters of any model noise.
  constexpr std::uint64_t kBase = 1ull << 40;
  if (!std::isfinite(cell.theta)) cell.theta = 2.0 * M_PI * uniform01(hash3(ctx.seed, std::uint64_t(i), ~0ull));
  const Field& phi = cell.patch.phi;
  Field& f1 = cell.fields[0];
  Field& f2 = cell.fields[1];
  const double a = angle_factor * cell.theta;
  for (Eigen::Index k = 0; k < phi.size(); ++k) {
    const double w = stencil::weight(phi[k]) * m;
    if (mode == "noise") {
      f1[k] = w * normal(ctx.seed, std::uint64_t(i), kBase + 2 * std::uint64_t(k));
      f2[k] = w * normal(ctx.seed, std::uint64_t(i), kBase + 2 * std::uint64_t(k) + 1);
    } else {
      f1[k] = w * std::cos(a);
      f2[k] = w * std::sin(a);
    }
  }
}

}  // namespace

void TwoFieldModel::declare_init(io::ParamRegistry& r, const std::string& prefix, const std::string& what,
                                 const std::string& direction) {
  r.text(prefix + ".init", "direction", {"direction", "noise"},
         "initial " + what + ": direction = " + direction + "; noise = N(0,1) per point")
      .real(prefix + ".init_magnitude", 0.1, 0.0, 1e3, "1",
            "scale of the initial " + what + " (times the cell weight (1 + phi)/2)");
}

TwoFieldModel::TwoFieldModel(const io::Params& p, const SimConfig& cfg, const std::string& prefix, double elastic,
                             double angle_factor)
    : tau_(cfg.tau),
      init_(p.text(prefix + ".init")),
      init_m_(p.real(prefix + ".init_magnitude")),
      angle_factor_(angle_factor),
      solver_(PatchSolver::linear_operator(cfg.patch, cfg.grid.h, cfg.tau / elastic, 0.0,
                                           std::max(1, omp_get_max_threads()))),
      elastic_(elastic),
      h_(cfg.grid.h),
      scratch_(4, cfg.patch) {
  prepare_patch_size(cfg.patch);
}

void TwoFieldModel::prepare_patch_size(int L) {
  if (!spectral_.count(L)) spectral_[L] = std::make_unique<SpectralSolver>(L, h_, std::max(1, omp_get_max_threads()));
}

std::vector<double> TwoFieldModel::scalar_values(const CellView& c) const {
  const auto m = stencil::weighted_mean(c.cell.patch.phi, c.cell.fields[0], c.cell.fields[1]);
  return {m[0], m[1]};
}

void TwoFieldModel::init_cell(int i, CellState& cell, const ModelContext& ctx) const {
  if (!std::isnan(cell.fields[0][0])) return;  // given (tests, restored state)
  init_two_fields(i, cell, ctx, init_, init_m_, angle_factor_);
}

void TwoFieldModel::implicit_fields(const CellView& c, const std::vector<Field>& base, double te,
                                    std::vector<Field>& out) const {
  out.resize(2);
  explicit_rate(c, out[0], out[1]);
  const int t = omp_get_thread_num();
  SpectralSolver::Coefficients k;
  k.a1 = te / elastic_;
  for (int q = 0; q < 2; ++q) {
    out[q] = base[q] + te * out[q];
    spectral_.at(c.cell.patch.size())->solve(out[q], t, k);
  }
}

void TwoFieldModel::finish_step(int, CellState& cell, const CellView&, const ModelContext&) const {
  const auto m = stencil::weighted_mean(cell.patch.phi, cell.fields[0], cell.fields[1]);
  cell.theta = std::atan2(m[1], m[0]) / angle_factor_;
}

std::array<double, 2> TwoFieldModel::implicit_update(CellState& cell, const ModelContext& ctx, Field& rhs0,
                                                     Field& rhs1) const {
  if (ctx.tau != tau_) throw Error("internal: " + name() + " model built for another time step");
  const int t = omp_get_thread_num();
  solver_->solve(rhs0, t);
  solver_->solve(rhs1, t);
  cell.fields[0].swap(rhs0);
  cell.fields[1].swap(rhs1);
  const auto m = stencil::weighted_mean(cell.patch.phi, cell.fields[0], cell.fields[1]);
  return {m[0], m[1]};
}

}  // namespace cellfield::solver::models
