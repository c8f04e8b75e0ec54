#pragma once
// Small simulation set-ups shared by the solver tests.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "cellfield/io/params.hpp"
#include "cellfield/solver/config.hpp"
#include "cellfield/solver/initial_conditions.hpp"
#include "cellfield/solver/simulation.hpp"

namespace cellfield::test {

// The unit tests of the stabilized scheme (and of what does not depend on the
// scheme) start from it, with the conserved model as written (physics.Ar = 0);
// the implicit scheme's tests set numerics.scheme, the area tests physics.Ar.
inline io::Params small_params(std::vector<std::string> set) {
  std::vector<std::string> base = {"domain.lx=12",      "domain.ly=12", "numerics.patch_size=64",
                                   "init.relax_time=0", "run.t_end=1",  "numerics.scheme=\"stabilized\"",
                                   "physics.Ar=0"};
  base.insert(base.end(), set.begin(), set.end());
  return io::load_params(solver::solver_parameters(), "", base);
}

inline std::vector<solver::CellState> discs(const io::Params& p, const std::vector<solver::Disc>& d) {
  const auto cfg = solver::SimConfig::from(p);
  std::vector<solver::CellState> out;
  for (const auto& x : d) out.push_back(solver::make_disc_cell(x, cfg));
  return out;
}

inline double patch_sum(const solver::CellState& c) { return c.patch.phi.sum(); }

// Three overlapping cells, one straddling the periodic boundary, with random
// values on top of their discs: phi = 0.5 phi_disc + 0.45 u, u uniform in
// (-0.95, 0.95) (mt19937_64, seed 42); with n_fields > 0, each cell also gets
// that many fields of values 0.8 u (the polar and nematic models' own fields).
inline std::vector<solver::CellState> random_discs(const io::Params& p, int n_fields = 0) {
  auto cells = discs(p, {{5.0, 5.0, 3.0}, {8.0, 6.0, 3.0}, {11.5, 6.0, 2.5}});
  std::mt19937_64 gen(42);
  std::uniform_real_distribution<double> u(-0.95, 0.95);
  for (auto& c : cells) {
    for (int k = 0; k < c.patch.phi.size(); ++k) c.patch.phi[k] = 0.5 * c.patch.phi[k] + 0.45 * u(gen);
    if (n_fields > 0) {
      c.fields.assign(std::size_t(n_fields), solver::Field(c.patch.phi.size()));
      for (auto& f : c.fields)
        for (int k = 0; k < f.size(); ++k) f[k] = 0.8 * u(gen);
    }
  }
  return cells;
}

// A site of an L x L patch in the cell's interior region (the central 24 x 24
// points), where every energy term is active.
inline int interior_site(std::mt19937& pick, int L) {
  const int a = L / 2 - 12 + int(pick() % 24), b = L / 2 - 12 + int(pick() % 24);
  return b * L + a;
}

// The largest relative error, over 12 interior sites of each cell, between
// the central difference (step delta) of the energy `term` with respect to
// phi and the term's chemical potential mu; the error is relative to
// max(|mu|, floor(mu)), floor(mu) the floor for cell k's mu.
template <class Floor>
double worst_phi_difference(solver::Simulation& sim, const std::string& term, double delta, Floor floor) {
  const double h2 = sim.config().grid.h * sim.config().grid.h;
  const int L = sim.config().patch;
  std::mt19937 pick(7);
  double worst = 0;
  for (int k = 0; k < sim.n_cells(); ++k) {
    const solver::Field mu = sim.chemical_potential(k, term);
    const double lo = floor(mu);
    for (int trial = 0; trial < 12; ++trial) {
      const int idx = interior_site(pick, L);
      const double orig = sim.cells()[k].patch.phi[idx];
      sim.cells_mut()[k].patch.phi[idx] = orig + delta;
      const double ep = sim.energies().at(term);
      sim.cells_mut()[k].patch.phi[idx] = orig - delta;
      const double em = sim.energies().at(term);
      sim.cells_mut()[k].patch.phi[idx] = orig;
      const double fd = (ep - em) / (2 * delta) / h2;
      worst = std::max(worst, std::abs(fd - mu[idx]) / std::max(std::abs(mu[idx]), lo));
    }
  }
  return worst;
}

}  // namespace cellfield::test
