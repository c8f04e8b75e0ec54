// Area drift of each model over a fixed run (docs/models.md reports these
// figures). The advection with a velocity that varies over the cell (polar,
// nematic) does not conserve int phi as written; the default corrected form
// and the uniform-velocity models do.
// Run: three cells in a 12 x 12 box, 0.5 of passive relaxation, then t = 1 at
// the paper's medium v0 of the model, tau = 0.001 (nematic: 0.0005). The bounds
// on polar and nematic are regression guards on the measured drift, not a
// claim that it is small.
#include <gtest/gtest.h>

#include <cmath>

#include "model_helpers.hpp"
#include "reference/reference.hpp"

using namespace cellfield;

namespace {

struct Drift {
  double mass, area;  // largest relative change of int (1 + phi)/2 and of the area phi > 0
};

Drift measure(const std::string& model, double v0, double tau, double t = 1.0,
              const std::string& advection = "corrected") {
  auto p = test::small_params({"init.n_cells=3", "model.name=\"" + model + "\"", fmt::format("physics.v0={}", v0),
                               "numerics.advection=\"" + advection + "\"", fmt::format("numerics.tau={}", tau),
                               "polar.init_magnitude=1", "nematic.init_magnitude=0.7", "nematic.init=\"noise\"",
                               "run.seed=2"});
  solver::Simulation sim(p, test::discs(p, {{4.0, 4.0, 2.6}, {8.5, 4.5, 2.6}, {6.0, 9.0, 2.6}}));
  sim.relax(0.5);
  const double h2 = sim.config().grid.h * sim.config().grid.h;
  auto mass = [&](const solver::CellState& c) { return 0.5 * (1.0 + c.patch.phi).sum() * h2; };
  auto area = [&](const solver::CellState& c) { return double((c.patch.phi > 0).count()) * h2; };
  std::vector<double> m0, a0;
  for (const auto& c : sim.cells()) {
    m0.push_back(mass(c));
    a0.push_back(area(c));
  }
  const long steps = std::lround(t / tau);
  for (long s = 0; s < steps; ++s) sim.step();
  Drift d{0, 0};
  for (int i = 0; i < sim.n_cells(); ++i) {
    d.mass = std::max(d.mass, std::abs(mass(sim.cells()[i]) / m0[i] - 1));
    d.area = std::max(d.area, std::abs(area(sim.cells()[i]) / a0[i] - 1));
  }
  std::printf("area drift %-10s v0 = %5.1f tau = %.4g t = %g: int (1+phi)/2: %.2e, area(phi > 0): %.2e\n",
              model.c_str(), v0, tau, t, d.mass, d.area);
  return d;
}

// The advective form's drift: more than 1e-3, and the measured amount of
// tests/reference/data/area_drift/MODEL_advective.json.
void expect_advective_drift(const std::string& model, double v0, double tau, double t) {
  const Drift d = measure(model, v0, tau, t, "advective");
  EXPECT_GT(d.mass, 1e-3);
  test::check_reference(fmt::format("area_drift/{}_advective", model), {{"mass_drift", d.mass}, {"area_drift", d.area}},
                        1e-6,
                        fmt::format("largest relative change of int (1 + phi)/2 and of the area phi > 0 over the "
                                    "cells: {}, v0 = {}, tau = {}, t = {}, numerics.advection = advective "
                                    "(test_area_drift.cpp)",
                                    model, v0, tau, t));
}

}  // namespace

TEST(AreaDrift, Random) { EXPECT_LT(measure("random", 2.4, 0.001).mass, 1e-10); }
TEST(AreaDrift, Elongation) { EXPECT_LT(measure("elongation", 2.0, 0.001).mass, 1e-10); }
// Varying velocities: the default "corrected" advection gives the area change
// of v . grad phi back at the interface, so int phi is kept to round-off.
TEST(AreaDrift, Polar) { EXPECT_LT(measure("polar", 2.4, 0.001).mass, 1e-10); }
TEST(AreaDrift, Nematic) { EXPECT_LT(measure("nematic", 24.0, 0.0005, 0.5).mass, 1e-10); }
// The equation as written (numerics.advection = "advective") drifts: more than
// 1e-3 (the claim of docs/models.md), and by the measured amount, compared with
// tests/reference/data/area_drift/*.json (docs/testing.md).
TEST(AreaDrift, PolarAsWrittenDrifts) { expect_advective_drift("polar", 2.4, 0.001, 1.0); }
TEST(AreaDrift, NematicAsWrittenDrifts) { expect_advective_drift("nematic", 24.0, 0.0005, 0.5); }
