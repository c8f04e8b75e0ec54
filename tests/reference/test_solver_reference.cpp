// Solver references: short runs of each activity model with the stabilized
// scheme (numerics.scheme = "stabilized", fixed steps), their energies, cell
// areas, masses, centres and speeds compared with
// tests/reference/data/models/<model>.json (docs/testing.md). A change of the
// stabilized scheme, a term or a model that moves any of these numbers by more
// than the tolerance fails here; an intended change regenerates the files.
#include <gtest/gtest.h>

#include <cmath>

#include "model_helpers.hpp"
#include "reference/reference.hpp"

using namespace cellfield;

namespace {

// The stabilized scheme is deterministic (bitwise, whatever the thread count);
// 1e-8 leaves room for another compiler's rounding carried over 300 steps.
constexpr double kRelTol = 1e-8;

struct Case {
  std::string model;
  double v0, tau;
};

void check_model(const Case& c) {
  // Three cells in a 12 x 12 box, as the area-drift measurements
  // (tests/unit/models/test_area_drift.cpp), shorter: 0.1 of passive
  // relaxation, then 0.2 at the model's medium v0.
  auto p = test::small_params({"init.n_cells=3", "model.name=\"" + c.model + "\"", fmt::format("physics.v0={}", c.v0),
                               fmt::format("numerics.tau={}", c.tau), "polar.init_magnitude=1",
                               "nematic.init_magnitude=0.7", "nematic.init=\"noise\"", "run.seed=2"});
  solver::Simulation sim(p, test::discs(p, {{4.0, 4.0, 2.6}, {8.5, 4.5, 2.6}, {6.0, 9.0, 2.6}}));
  sim.relax(0.1);
  const long steps = std::lround(0.2 / c.tau);
  for (long s = 0; s < steps; ++s) sim.step();
  test::RefValues v;
  for (const auto& [name, e] : sim.energies()) v["energy." + name] = e;
  v["energy.total"] = sim.total_energy();
  const double h2 = sim.config().grid.h * sim.config().grid.h;
  const io::Frame f = sim.frame();
  for (int i = 0; i < sim.n_cells(); ++i) {
    const auto& phi = sim.cells()[i].patch.phi;
    const std::string k = "cell" + std::to_string(i) + ".";
    v[k + "area"] = double((phi > 0).count()) * h2;  // area of phi > 0
    v[k + "mass"] = 0.5 * (1.0 + phi).sum() * h2;    // int (1 + phi)/2
    v[k + "x"] = f.cells[i].com[0];
    v[k + "y"] = f.cells[i].com[1];
    v[k + "speed"] = std::hypot(f.cells[i].velocity[0], f.cells[i].velocity[1]);
  }
  test::check_reference("models/" + c.model, v, kRelTol,
                        fmt::format("3 cells, 12 x 12 box, stabilized scheme, tau = {}, relax 0.1, then t = 0.2 at "
                                    "v0 = {} (tests/reference/test_solver_reference.cpp)",
                                    c.tau, c.v0));
}

}  // namespace

TEST(ReferenceModels, Random) { check_model({"random", 2.4, 0.001}); }
TEST(ReferenceModels, Elongation) { check_model({"elongation", 2.0, 0.001}); }
TEST(ReferenceModels, Polar) { check_model({"polar", 2.4, 0.001}); }
TEST(ReferenceModels, Nematic) { check_model({"nematic", 24.0, 0.0005}); }
