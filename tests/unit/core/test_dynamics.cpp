// Properties of the dynamics: energy decrease without activity, conservation of
// each cell's integral of phi, the relaxed interface profile, repulsion.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_helpers.hpp"

using namespace cellfield;

TEST(Dynamics, EnergyNeverIncreasesWithoutActivity) {
  // Gradient flow (v0 = 0, full variation): the discrete energy must not grow
  // in a time step (tolerance 1e-12 |F| for round-off). A patch re-centring is
  // not a time step: it wraps far-field values of phi_i to the other side of
  // its patch, which moves the tiny B(phi_i) w(phi_j) overlap of the far field;
  // its effect is bounded separately (1e-5 |F|, docs/numerics.md).
  auto p = test::small_params({"init.n_cells=3", "physics.v0=0", "numerics.tau=0.0025"});
  solver::Simulation sim(p, test::discs(p, {{4.0, 4.0, 2.6}, {8.5, 4.5, 2.6}, {6.0, 9.0, 2.6}}));
  double e = sim.total_energy();
  const double e0 = e;
  int increases = 0, recentrings = 0;
  double worst = 0, worst_recentre = 0;
  for (int s = 0; s < 2000; ++s) {
    std::vector<io::PatchPlacement> before;
    for (const auto& c : sim.cells()) before.push_back(c.patch.placement());
    sim.step();
    bool moved = false;
    for (int i = 0; i < sim.n_cells(); ++i)
      moved = moved || before[i].ox != sim.cells()[i].patch.placement().ox ||
              before[i].oy != sim.cells()[i].patch.placement().oy;
    const double en = sim.total_energy();
    if (moved) {
      ++recentrings;
      worst_recentre = std::max(worst_recentre, (en - e) / std::abs(e));
    } else if (en > e + 1e-12 * std::abs(e)) {
      ++increases;
      worst = std::max(worst, en - e);
    }
    e = en;
  }
  EXPECT_EQ(increases, 0) << "largest increase " << worst;
  EXPECT_LT(worst_recentre, 1e-5) << "over " << recentrings << " re-centrings";
  EXPECT_LT(e, e0);  // and it did relax
}

TEST(Dynamics, IntegralOfPhiConservedRandomModel) {
  auto p = test::small_params({"init.n_cells=3", "physics.v0=2.4", "numerics.tau=0.02", "random.D_r=0.1"});
  solver::Simulation sim(p, test::discs(p, {{4.0, 4.0, 2.6}, {8.5, 4.5, 2.6}, {6.0, 9.0, 2.6}}));
  std::vector<double> m0;
  for (const auto& c : sim.cells()) m0.push_back(test::patch_sum(c));
  std::array<double, 2> c0 = sim.cells()[0].com;
  for (int s = 0; s < 2000; ++s) sim.step();
  for (int i = 0; i < sim.n_cells(); ++i) {
    const double m = test::patch_sum(sim.cells()[i]);
    EXPECT_LT(std::abs(m - m0[i]) / std::abs(m0[i]), 1e-10) << "cell " << i;
  }
  // The cells moved (so the conservation is not trivial), crossing patch re-centrings.
  const auto c1 = sim.cells()[0].com;
  EXPECT_GT(std::hypot(c1[0] - c0[0], c1[1] - c0[1]), 2.0);
}

TEST(Dynamics, RelaxedSingleCellHasTanhProfile) {
  // Start from a profile twice too wide; after relaxation the distance between
  // the phi = -1/2 and phi = +1/2 crossings must be 2 sqrt(2) eps artanh(1/2).
  auto p = test::small_params({"init.n_cells=1", "init.radius=3", "physics.v0=0", "numerics.tau=0.01"});
  const auto cfg = solver::SimConfig::from(p);
  solver::CellState c = solver::make_disc_cell({6.0, 6.0, 3.0}, cfg);
  const int L = cfg.patch;
  const double h = cfg.grid.h;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double rx = (c.patch.placement().ox + a) * h - 6.0, ry = (c.patch.placement().oy + b) * h - 6.0;
      c.patch.phi[b * L + a] = std::tanh((3.0 - std::hypot(rx, ry)) / (2 * std::sqrt(2.0) * cfg.eps));
    }
  solver::Simulation sim(p, {c});
  for (int s = 0; s < 1000; ++s) sim.step();
  // Along the patch row through the centre, find the crossings right of it.
  const auto& cell = sim.cells()[0];
  const int b = int(std::lround(cell.com[1] / h)) - cell.patch.placement().oy;
  const int a0 = int(std::lround(cell.com[0] / h)) - cell.patch.placement().ox;
  auto crossing = [&](double level) {
    for (int a = a0; a < L - 1; ++a) {
      const double f0 = cell.patch.phi[b * L + a], f1 = cell.patch.phi[b * L + a + 1];
      if (f0 >= level && f1 < level) return (a + (f0 - level) / (f0 - f1)) * h;
    }
    return std::nan("");
  };
  const double width = crossing(-0.5) - crossing(0.5);
  const double expected = 2 * std::sqrt(2.0) * cfg.eps * std::atanh(0.5);
  EXPECT_NEAR(width / expected, 1.0, 0.05) << "width " << width << " expected " << expected;
}

namespace {
// Two cells of radius 2.8 driven head-on into each other (random model,
// D_r = 0, facing directions) for 1.5 time units; returns the final centre
// distance and the largest overlap int phit_0 phit_1.
std::pair<double, double> head_on(const std::vector<std::string>& set) {
  std::vector<std::string> all = {"init.n_cells=2", "init.radius=2.8", "random.D_r=0", "domain.lx=24", "domain.ly=12"};
  all.insert(all.end(), set.begin(), set.end());
  auto p = test::small_params(all);
  solver::Simulation sim(p, test::discs(p, {{9.0, 6.0, 2.8}, {15.0, 6.0, 2.8}}));
  sim.cells_mut()[0].theta = 0.0;
  sim.cells_mut()[1].theta = M_PI;
  const int L = sim.config().patch;
  const double h = sim.config().grid.h;
  auto overlap = [&] {
    // Both patches index the same global points, offset by the origin difference.
    const auto& c0 = sim.cells()[0];
    const auto& c1 = sim.cells()[1];
    double s = 0;
    const int dx = c1.patch.placement().ox - c0.patch.placement().ox;
    const int dy = c1.patch.placement().oy - c0.patch.placement().oy;
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a) {
        const int a1 = a - dx, b1 = b - dy;
        if (a1 < 0 || a1 >= L || b1 < 0 || b1 >= L) continue;
        s += 0.25 * (1 + c0.patch.phi[b * L + a]) * (1 + c1.patch.phi[b1 * L + a1]);
      }
    return s * h * h;
  };
  double max_overlap = 0;
  const long steps = std::lround(1.5 / sim.config().tau);
  for (long s = 0; s < steps; ++s) {
    sim.step();
    max_overlap = std::max(max_overlap, overlap());
  }
  return {std::abs(sim.cells()[1].com[0] - sim.cells()[0].com[0]), max_overlap};
}

void expect_repulsion(const std::vector<std::string>& set, double v0) {
  const auto [d, max_overlap] = head_on(set);
  const double area = M_PI * 2.8 * 2.8;
  // Free discs would pass through each other: relative travel 2 v0 1.5 > 2 R.
  ASSERT_GT(2 * v0 * 1.5, 2 * 2.8);
  EXPECT_GT(d, 2.8) << "centres closer than one radius: the cells did not repel";
  EXPECT_LT(max_overlap, 0.1 * area) << "overlap exceeded 10 % of a cell's area";
}
}  // namespace

TEST(Dynamics, PressedCellsRepelAndOverlapStaysBounded) {
  // Default scheme (S = 1000) at the time steps of docs/numerics.md.
  expect_repulsion({"physics.v0=2.4", "numerics.tau=0.001"}, 2.4);
  expect_repulsion({"physics.v0=3.6", "numerics.tau=0.0005"}, 3.6);
}

TEST(Dynamics, LinearizedSchemeRepelsAtLargerStep) {
  expect_repulsion({"physics.v0=2.0", "numerics.tau=0.01", "numerics.scheme=\"linearized\""}, 2.0);
}

TEST(Dynamics, TooLargeStepLetsCellsPassThrough) {
  // The accuracy limit is real: at v0 = 3.6 and tau = 0.001 with the default
  // S = 1000 the cells end up closer than one radius (docs/numerics.md).
  const auto [d, max_overlap] = head_on({"physics.v0=3.6", "numerics.tau=0.001"});
  EXPECT_LT(d, 2.8);
}

TEST(InitialConditions, ClippedDiscsDoNotOverlapAndKeepTheirGap) {
  // Radius 3, centres 5 apart across the periodic boundary (x = 1 and x = 20 in
  // a 24 x 12 box): plain discs overlap by 1; clipped, the phi = 0 lines are
  // init.gap = 0.6 apart on the bisector, and a third, distant cell is a plain disc.
  auto p = test::small_params({"domain.lx=24", "init.n_cells=3", "init.radius=3", "init.gap=0.6"});
  const auto cfg = solver::SimConfig::from(p);
  ASSERT_TRUE(cfg.clip_discs);  // the default
  const std::vector<solver::Disc> discs = {{1.0, 6.0, 3.0}, {20.0, 6.0, 3.0}, {10.5, 6.0, 3.0}};
  const auto cells = solver::make_initial_cells(discs, cfg);
  const auto plain = solver::make_disc_cell(discs[2], cfg);
  EXPECT_EQ((cells[2].patch.phi - plain.patch.phi).abs().maxCoeff(), 0.0);
  // Map each cell's phi > 0 points to the grid; count the points of both.
  const int nx = cfg.grid.nx, ny = cfg.grid.ny, L = cfg.patch;
  std::vector<int> count(std::size_t(nx) * ny, 0);
  // Along y = 6: the leftmost point of cell 0 and the rightmost of cell 1 (shifted by -lx).
  double x_left_of_0 = 1e9, x_right_of_1 = -1e9;
  const double h = cfg.grid.h;
  for (int i = 0; i < 2; ++i) {
    const auto& c = cells[std::size_t(i)];
    const auto& pl = c.patch.placement();
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a) {
        if (c.patch.phi[b * L + a] <= 0) continue;
        ++count[std::size_t(io::wrap_index(pl.oy + b, ny)) * nx + io::wrap_index(pl.ox + a, nx)];
        if (std::abs((pl.oy + b) * h - 6.0) < 0.5 * h) {
          const double x = (pl.ox + a) * h;  // unwrapped, near its own centre
          if (i == 0) x_left_of_0 = std::min(x_left_of_0, x);
          if (i == 1) x_right_of_1 = std::max(x_right_of_1, x - 24.0);
        }
      }
  }
  for (int n : count) ASSERT_LE(n, 1) << "two clipped cells share a point with phi > 0";
  // Cell 1 is at -4 (minimum image): the bisector is at x = -1.5, and the cells
  // end 0.3 either side of it (to about one grid spacing).
  EXPECT_NEAR(x_left_of_0, -1.5 + 0.3, 1.5 * h);
  EXPECT_NEAR(x_right_of_1, -1.5 - 0.3, 1.5 * h);
  // With init.shape = disc the same discs overlap.
  auto q = test::small_params({"domain.lx=24", "init.n_cells=3", "init.radius=3", "init.shape=\"disc\""});
  EXPECT_FALSE(solver::SimConfig::from(q).clip_discs);
}

namespace {
// Fraction of the grid inside phi > 0 of at least one cell, and inside two.
std::pair<double, double> coverage(const std::vector<solver::CellState>& cells, const io::Grid& g) {
  std::vector<int> count(std::size_t(g.nx) * g.ny, 0);
  for (const auto& c : cells) {
    const int L = c.patch.size();
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a)
        if (c.patch.phi[b * L + a] > 0) ++count[std::size_t(c.patch.global_y(b, g)) * g.nx + c.patch.global_x(a, g)];
  }
  double one = 0, two = 0;
  for (int k : count) one += k >= 1, two += k >= 2;
  return {one / count.size(), two / count.size()};
}
}  // namespace

TEST(InitialConditions, ClippedCellsCoverThePackingOfTheBox) {
  // 16 cells in 40 x 40 (a 4 x 4 lattice, jittered): with packing_target =
  // covered the cut cells' phi > 0 covers the packing to within 0.3 % of the
  // box, without overlap; the discs' meaning covers less (the caps cut off).
  for (double packing : {0.8, 0.9}) {
    const auto p = io::load_params(solver::solver_parameters(), "",
                                   {"domain.lx=40", "domain.ly=40", "numerics.patch_size=96", "init.n_cells=16",
                                    "init.packing=" + std::to_string(packing), "init.relax_time=0"});
    const auto cfg = solver::SimConfig::from(p);
    const auto cells = solver::make_initial_cells(solver::initial_discs(cfg), cfg);
    const auto [covered, overlap] = coverage(cells, cfg.grid);
    EXPECT_NEAR(covered, packing, 0.003) << packing;
    EXPECT_EQ(overlap, 0.0);
    const auto q = io::load_params(
        solver::solver_parameters(), "",
        {"domain.lx=40", "domain.ly=40", "numerics.patch_size=96", "init.n_cells=16",
         "init.packing=" + std::to_string(packing), "init.relax_time=0", "init.packing_target=\"discs\""});
    const auto cq = solver::SimConfig::from(q);
    const auto old = coverage(solver::make_initial_cells(solver::initial_discs(cq), cq), cq.grid);
    EXPECT_LT(old.first, packing - 0.01) << packing;
  }
  // Beyond what the cut cells can cover (the gaps): each fills its Voronoi cell.
  const auto p = io::load_params(solver::solver_parameters(), "",
                                 {"domain.lx=40", "domain.ly=40", "numerics.patch_size=96", "init.n_cells=16",
                                  "init.packing=1.2", "init.relax_time=0"});
  const auto cfg = solver::SimConfig::from(p);
  const auto [covered, overlap] = coverage(solver::make_initial_cells(solver::initial_discs(cfg), cfg), cfg.grid);
  EXPECT_GT(covered, 0.9);
  EXPECT_LT(covered, 1.0);
  EXPECT_EQ(overlap, 0.0);
}

TEST(Dynamics, ACellInTwoPiecesIsFoundAndMeasured) {
  // Cell 0 gets a second, smaller disc on its patch; cell 1 stays whole.
  auto p = test::small_params({"init.n_cells=2", "init.radius=2"});
  const auto cfg = solver::SimConfig::from(p);
  auto cells = test::discs(p, {{4.0, 6.0, 2.0}, {9.0, 6.0, 2.0}});
  solver::CellState& c = cells[0];
  const int L = cfg.patch;
  long big = 0, small = 0;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double x = c.patch.x(a, cfg.grid), y = c.patch.y(b, cfg.grid);
      double& v = c.patch.phi[b * L + a];
      v = std::max(v, std::tanh((1.0 - std::hypot(x - 4.0, y - 9.5)) / (std::sqrt(2.0) * cfg.eps)));
      big += v > 0 && y < 8.0;
      small += v > 0 && y >= 8.0;
    }
  ASSERT_GT(small, 0);
  solver::Simulation sim(p, cells);
  const auto pieces = sim.cell_pieces();
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[0].count, 2);
  EXPECT_DOUBLE_EQ(pieces[0].outside_largest, double(small) / double(big + small));
  EXPECT_EQ(pieces[1].count, 1);
  EXPECT_EQ(pieces[1].outside_largest, 0.0);
}
