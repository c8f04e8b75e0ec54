#pragma once
// Small simulation set-ups shared by the solver tests.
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

}  // namespace cellfield::test
