// Polar model on a single cell: |P| relaxes to ~1 inside and 0 outside; with
// v0 > 0 the cell moves.
#include <gtest/gtest.h>

#include <cmath>

#include "model_helpers.hpp"

using namespace cellfield;

namespace {

// A cell of radius 5 (the paper's cells have r ~ 5.4): P's coherence length
// sqrt(1/c_p) = 1 is then well below the radius.
io::Params polar_params(double v0, double tau) {
  return test::small_params({"domain.lx=16", "domain.ly=16", "numerics.patch_size=96", "init.n_cells=1",
                             "init.radius=5", "model.name=\"polar\"", fmt::format("physics.v0={}", v0),
                             fmt::format("numerics.tau={}", tau), "run.seed=3"});
}

solver::Simulation polar_cell(double v0, double tau) {
  auto p = polar_params(v0, tau);
  return solver::Simulation(p, test::discs(p, {{8.0, 8.0, 5.0}}));
}

}  // namespace

TEST(Polar, MagnitudeRelaxesToOneInsideZeroOutside) {
  auto sim = polar_cell(0.0, 0.005);
  for (int s = 0; s < 1600; ++s) sim.step();  // t = 8: the growth rate of |P| is c_p/Pa = 1
  const auto& c = sim.cells()[0];
  const solver::Field norm = (c.fields[0].square() + c.fields[1].square()).sqrt();
  const int L = sim.config().patch;
  const double h = sim.config().grid.h;
  // Inside: within 2.5 of the centre (2.5 from the boundary); outside: 4 beyond the boundary.
  double in = 0, out_max = 0;
  long n_in = 0;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double r =
          std::hypot(c.patch.x(a, sim.config().grid) - c.com[0], c.patch.y(b, sim.config().grid) - c.com[1]);
      if (r > 5.0 + 4.0) out_max = std::max(out_max, norm[b * L + a]);
      if (r < 2.5) {
        in += norm[b * L + a];
        ++n_in;
      }
    }
  in /= n_in;
  (void)h;
  std::printf("polar: mean |P| (r < 2.5) = %.4f, max |P| (4 outside) = %.2e\n", in, out_max);
  EXPECT_NEAR(in, 1.0, 0.05);
  EXPECT_LT(out_max, 0.02);
}

TEST(Polar, CellMovesWithActivity) {
  // The speed is at most v0 |P| ~ v0; after t = 3 of polarisation at v0 = 0,
  // require a displacement of at least a quarter of v0 t over t = 3 at v0 = 1.2.
  auto sim = polar_cell(0.0, 0.001);
  for (int s = 0; s < 3000; ++s) sim.step();
  solver::Simulation act(polar_params(1.2, 0.001), sim.cells());
  const auto c0 = act.cells()[0].com;
  for (int s = 0; s < 3000; ++s) act.step();
  const auto c1 = act.cells()[0].com;
  const double d = std::hypot(c1[0] - c0[0], c1[1] - c0[1]);
  std::printf("polar: displacement over t = 3 at v0 = 1.2: %.3f (polarity %.3f %.3f)\n", d, act.cells()[0].polarity[0],
              act.cells()[0].polarity[1]);
  EXPECT_GT(d, 0.25 * 1.2 * 3.0);
  // Passive control: no motion without activity.
  const auto p0 = sim.cells()[0].com;
  for (int s = 0; s < 3000; ++s) sim.step();
  EXPECT_LT(std::hypot(sim.cells()[0].com[0] - p0[0], sim.cells()[0].com[1] - p0[1]), 0.05);
}
