// The spectrum of the implicit step's fixed-point map (docs/numerics.md, "The
// spectrum of the map"): sets up a run from parameters, advances it with the
// default step control to --at, then for each --tau prints the iteration
// counts of one try and the largest eigenvalues of the linearised map at its
// converged state, with where each mode sits (Simulation::map_spectrum).
//
//   ./map_spectrum --set domain.lx=40 --set ... --at 0.3 --tau 0.005 0.01 0.02
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include <cmath>
#include <cstdio>

#include "cellfield/io/error.hpp"
#include "cellfield/io/params.hpp"
#include "cellfield/solver/config.hpp"
#include "cellfield/solver/simulation.hpp"

using namespace cellfield;

int main(int argc, char** argv) {
  CLI::App app{"eigenvalues of the implicit step's fixed-point map (prints figures)"};
  std::string config;
  std::vector<std::string> set;
  std::vector<double> taus{0.01};
  double at = 0;
  int krylov = 40, modes = 8, threads = 1;
  bool at_solution = false;
  std::string dump;
  app.add_option("config", config, "parameter file (TOML; none: the defaults)");
  app.add_option("--set", set, "parameter override key=value (repeatable)");
  app.add_option("--at", at, "advance to this time first (default step control)");
  app.add_option("--tau", taus, "step sizes of the tries")->expected(1, 64);
  app.add_option("--krylov", krylov, "Arnoldi dimension");
  app.add_option("--modes", modes, "modes to print");
  app.add_option("--threads", threads, "OpenMP threads");
  app.add_option("--dump", dump, "CSV of the leading modes on their two cells (prefix; one file per tau)");
  app.add_flag("--stiffness-at-solution", at_solution, "multigrid operators set up at the converged state");
  CLI11_PARSE(app, argc, argv);
  try {
    omp_set_num_threads(threads);
    const auto params = io::load_params(solver::solver_parameters(), config, set);
    solver::Simulation sim(params);
    sim.relax(params.real("init.relax_time"));
    if (at > 0) sim.advance_to(at);
    fmt::print("# {} cells at t = {:.4g}; E = dG/dU of the map at the converged try; its = iterations of the try\n",
               sim.n_cells(), sim.time());
    for (double tau : taus) {
      const auto s = sim.map_spectrum(tau, krylov, modes, at_solution);
      fmt::print("tau {:.4g}  te {:.4g}  its default {}  plain {}  tight {}  |G(U*) - U*| {:.1e}\n", tau, s.te,
                 s.iterations_default, s.iterations_plain, s.iterations_tight, s.fixed_point_residual);
      fmt::print("  {:>9} {:>9} {:>8}  {:<34} {:>7} {:>9}  {:>8} {:>8} {:>5} {:>6}\n", "Re", "Im", "resid",
                 "cells (share)", "phi@pk", "B_oth@pk", "shift0", "shift1", "corr", "extent");
      if (!dump.empty()) {
        std::FILE* f = std::fopen(fmt::format("{}_tau{}.csv", dump, tau).c_str(), "w");
        if (!f) throw Error("cannot write " + dump, ExitCode::input);
        fmt::print(f, "mode,eigenvalue,gx,gy,cell,component,phi\n");
        for (std::size_t k = 0; k < s.modes.size(); ++k)
          for (const auto& r : s.modes[k].samples)
            fmt::print(f, "{},{},{},{},{},{},{}\n", k, s.modes[k].re, r[0], r[1], r[2], r[3], r[4]);
        std::fclose(f);
      }
      for (const auto& m : s.modes) {
        std::string cells;
        for (std::size_t c = 0; c < std::min<std::size_t>(3, m.cells.size()); ++c)
          cells += fmt::format("{}({:.2f}) ", m.cells[c].first, m.cells[c].second);
        fmt::print("  {:>9.5f} {:>9.5f} {:>8.1e}  {:<34} {:>7.3f} {:>9.2e}  {:>8.3f} {:>8.3f} {:>5.2f} {:>6}\n", m.re,
                   m.im, m.residual, cells, m.phi_at_peak, m.others_B_at_peak, m.shift0, m.shift1, m.correlation,
                   m.extent);
      }
    }
  } catch (const Error& e) {
    fmt::print(stderr, "map_spectrum: {}\n", e.what());
    return int(e.code());
  } catch (const std::exception& e) {  // (a run failure while advancing, e.g. RuntimeFailure)
    fmt::print(stderr, "map_spectrum: {}\n", e.what());
    return int(ExitCode::runtime);
  }
  return 0;
}
