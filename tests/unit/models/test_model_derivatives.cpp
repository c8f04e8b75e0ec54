// The polar and nematic energies' variations (w.r.t. their own fields and
// w.r.t. phi) and the confinement's against central finite differences of the
// discrete energies, on random fields (as tests/unit/core/test_derivatives.cpp
// does for the core terms).
#include <gtest/gtest.h>

#include <random>

#include "models/builtin.hpp"
#include "sim_helpers.hpp"

using namespace cellfield;

namespace {

solver::Simulation random_state(const std::string& model, std::vector<std::string> extra = {}) {
  std::vector<std::string> set = {"init.n_cells=3", "model.name=\"" + model + "\"", "polar.beta=0.3",
                                  "nematic.gamma=0.4"};
  set.insert(set.end(), extra.begin(), extra.end());
  auto p = test::small_params(set);
  return solver::Simulation(p, test::random_discs(p, model == "polar" || model == "nematic" ? 2 : 0));
}

// Relative error with a floor of 1e-3 of the largest value on the patch: the
// FD of a total energy of order 1e2-1e3 carries a round-off of ~1e-8 absolute.
double rel_err(double fd, double an, double scale) { return std::abs(fd - an) / std::max(std::abs(an), 1e-3 * scale); }

// dF/dphi of `term` (an energy term or the model's energy) against the FD.
// The polar and nematic energies are polynomials of degree <= 2 in phi, so
// their central differences are exact for any step: a large one keeps the
// round-off small.
double worst_phi(solver::Simulation& sim, const std::string& term, double delta) {
  return test::worst_phi_difference(sim, term, delta,
                                    [](const solver::Field& mu) { return 1e-3 * mu.abs().maxCoeff(); });
}

// dF/d(field q) of the model's energy against the FD.
double worst_field(solver::Simulation& sim) {
  const auto& model = dynamic_cast<const solver::models::FieldModel&>(sim.model());
  const std::string term = model.energy_name();
  const double h2 = sim.config().grid.h * sim.config().grid.h, delta = 1e-4;
  const int L = sim.config().patch;
  std::mt19937 pick(11);
  double worst = 0;
  for (int k = 0; k < sim.n_cells(); ++k) {
    sim.energies();  // sums current
    solver::CellWork work;
    const auto var = model.variation(solver::CellView{sim.cells()[k], work, sim.config().grid});
    for (int q = 0; q < 2; ++q)
      for (int trial = 0; trial < 12; ++trial) {
        const int idx = test::interior_site(pick, L);
        const double orig = sim.cells()[k].fields[q][idx];
        sim.cells_mut()[k].fields[q][idx] = orig + delta;
        const double ep = sim.energies().at(term);
        sim.cells_mut()[k].fields[q][idx] = orig - delta;
        const double em = sim.energies().at(term);
        sim.cells_mut()[k].fields[q][idx] = orig;
        worst = std::max(worst, rel_err((ep - em) / (2 * delta) / h2, var[q][idx], var[q].abs().maxCoeff()));
      }
  }
  return worst;
}

}  // namespace

TEST(ModelDerivatives, PolarWrtP) {
  auto sim = random_state("polar");
  EXPECT_LT(worst_field(sim), 1e-6);
}

TEST(ModelDerivatives, PolarWrtPhi) {
  auto sim = random_state("polar");
  EXPECT_LT(worst_phi(sim, "frank_oseen", 1e-2), 1e-6);
}

TEST(ModelDerivatives, NematicWrtQ) {
  auto sim = random_state("nematic");
  EXPECT_LT(worst_field(sim), 1e-6);
}

TEST(ModelDerivatives, NematicWrtPhi) {
  auto sim = random_state("nematic");
  EXPECT_LT(worst_phi(sim, "landau_de_gennes", 1e-2), 1e-6);
}

TEST(ModelDerivatives, NematicDynamicsIsHalfTheDerivative) {
  // The convention of docs/models.md, d_t q_k = -(1/2) dF/dq_k: one explicit-part step of
  // a field with no Laplacian contribution (uniform q, uniform phi) moves q by
  // -(tau/2) dF/dq.
  auto p = test::small_params(
      {"init.n_cells=1", "init.radius=3", "model.name=\"nematic\"", "physics.v0=0", "numerics.tau=0.001"});
  auto cells = test::discs(p, {{6.0, 6.0, 3.0}});
  cells[0].patch.phi.setConstant(0.7);
  cells[0].fields.assign(2, solver::Field::Constant(cells[0].patch.phi.size(), 0.3));
  cells[0].fields[1].setConstant(-0.2);
  solver::Simulation sim(p, std::move(cells));
  const auto& model = dynamic_cast<const solver::models::FieldModel&>(sim.model());
  solver::CellWork work;
  const auto var = model.variation(solver::CellView{sim.cells()[0], work, sim.config().grid});
  const double q10 = sim.cells()[0].fields[0][100], d1 = var[0][100];
  solver::CellState& c = sim.cells_mut()[0];
  solver::ModelContext ctx{sim.config().grid, sim.config().tau, 0, 1};
  model.advance(0, c, solver::CellView{c, work, sim.config().grid}, ctx);
  EXPECT_NEAR(sim.cells()[0].fields[0][100] - q10, -0.5 * 0.001 * d1, 1e-12);
}

TEST(ModelDerivatives, ConfinementWrtPhi) {
  auto sim = random_state("random", {"domain.confinement=\"circle\"", "confinement.radius=4.5",
                                     "confinement.center_x=7", "confinement.center_y=6"});
  EXPECT_LT(worst_phi(sim, "confinement", 1e-4), 1e-6);
}
