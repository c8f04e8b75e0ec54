// Each energy term's discrete chemical potential against the central finite
// difference of the discrete energy, on random fields.
#include <gtest/gtest.h>

#include <random>

#include "sim_helpers.hpp"

using namespace cellfield;

namespace {

// Three overlapping cells, one straddling the periodic boundary, with random
// values in (-0.95, 0.95) on top of their discs.
solver::Simulation random_state(const std::vector<std::string>& set) {
  auto p = test::small_params(set);
  auto cells = test::random_discs(p);
  // Area targets away from the cells' areas, so that the area term is not at its minimum.
  for (std::size_t i = 0; i < cells.size(); ++i) cells[i].area0 = 20.0 + 3.0 * double(i);
  return solver::Simulation(p, std::move(cells));
}

solver::Simulation random_state(const std::string& interaction, double Ar = 0.0) {
  return random_state(
      {"init.n_cells=3", "numerics.interaction=\"" + interaction + "\"", "physics.Ar=" + std::to_string(Ar)});
}

void check_term(const std::string& interaction, const std::string& term, double Ar = 0.0) {
  auto sim = random_state(interaction, Ar);
  const double worst = test::worst_phi_difference(sim, term, 1e-5, [](const solver::Field&) { return 1e-3; });
  EXPECT_LT(worst, 1e-6) << term << " (" << interaction << ")";
}

}  // namespace

// Each term's local Jacobian (the linearized scheme's operator) against the
// central difference of its mu at the same point: d mu(x) / d phi(x), less the
// -kappa Laplacian's diagonal 4 kappa / h^2. Three random cells as above, in
// the linearized scheme (which computes w''), with the area constraint and a
// circular wall that cuts them.
void check_jacobian(const std::string& term) {
  auto sim = random_state({"init.n_cells=3", "numerics.scheme=\"linearized\"", "physics.Ar=0.01",
                           "domain.confinement=\"circle\"", "confinement.radius=5"});
  const double h = sim.config().grid.h;
  const double kappa = term == "cahn_hilliard" ? sim.config().eps / sim.config().Ca : 0.0;
  const int L = sim.config().patch;
  const double delta = 1e-5;
  double worst = 0.0, largest = 0.0;
  std::mt19937 pick(11);
  for (int k = 0; k < sim.n_cells(); ++k) {
    const solver::Field jac = sim.local_jacobian(k, term);
    for (int trial = 0; trial < 12; ++trial) {
      const int idx = test::interior_site(pick, L);
      const double orig = sim.cells()[k].patch.phi[idx];
      sim.cells_mut()[k].patch.phi[idx] = orig + delta;
      const double mp = sim.chemical_potential(k, term)[idx];
      sim.cells_mut()[k].patch.phi[idx] = orig - delta;
      const double mm = sim.chemical_potential(k, term)[idx];
      sim.cells_mut()[k].patch.phi[idx] = orig;
      const double fd = (mp - mm) / (2 * delta) - 4 * kappa / (h * h);
      worst = std::max(worst, std::abs(fd - jac[idx]) / std::max(std::abs(jac[idx]), 1.0));
      largest = std::max(largest, std::abs(jac[idx]));
    }
  }
  EXPECT_LT(worst, 1e-6) << term;
  EXPECT_GT(largest, 1.0) << term << ": the sampled Jacobian is too small to test anything";
}

TEST(Derivatives, LocalJacobiansMatchFiniteDifferences) {
  for (const char* t : {"cahn_hilliard", "interaction", "area", "confinement"}) check_jacobian(t);
}

TEST(Derivatives, CahnHilliardMatchesFiniteDifference) { check_term("full", "cahn_hilliard"); }
TEST(Derivatives, InteractionFullMatchesFiniteDifference) { check_term("full", "interaction"); }
TEST(Derivatives, AreaConstraintMatchesFiniteDifference) { check_term("full", "area", 0.01); }

TEST(Derivatives, LocalInteractionIsNotTheVariation) {
  // The local form drops w'(phi_k) sum B: its mu must differ from the FD of F_INT.
  auto full = random_state("full");
  auto local = random_state("local");
  const solver::Field a = full.chemical_potential(0, "interaction");
  const solver::Field b = local.chemical_potential(0, "interaction");
  EXPECT_GT((a - b).abs().maxCoeff(), 1e-3);
}

TEST(Derivatives, LaplacianOfQuadraticIsExact) {
  // 5-point Laplacian of a periodic cosine equals its discrete symbol times it.
  const int L = 32;
  const double h = 0.2;
  solver::Field f(L * L), lap;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) f[b * L + a] = std::cos(2 * M_PI * 3 * a / L) * std::cos(2 * M_PI * 2 * b / L);
  solver::laplacian(f, L, h, lap);
  const double sym = -4.0 / (h * h) * (std::pow(std::sin(M_PI * 3 / L), 2) + std::pow(std::sin(M_PI * 2 / L), 2));
  EXPECT_LT((lap - sym * f).abs().maxCoeff(), 1e-10);
}
