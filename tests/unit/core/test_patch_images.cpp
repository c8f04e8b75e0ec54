// The correction for the patch's periodic images (docs/numerics.md, "The
// patch's periodic images"): its source is the Laplacian's share of a linear
// mu continued across the seam; with it, cells on patches that cover less than
// half the box move as on the whole box (the paper's model), where without it
// they do not; and it keeps each cell's integral of phi.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <tuple>

#include "cellfield/solver/simulation.hpp"
#include "cellfield/solver/terms.hpp"
#include "images.hpp"
#include "sim_helpers.hpp"

using namespace cellfield;

TEST(PatchImages, SourceIsTheSeamsShareOfALinearField) {
  // mu = E . x on the patch, cut at the seam: the periodic 5-point Laplacian
  // sees a jump of E L h there; adding the source must give the Laplacian of
  // the linear field continued across the seam, zero everywhere.
  const int L = 24;
  const double h = 0.3;
  const std::array<double, 2> E{0.7, -1.3};
  solver::Field mu(L * L);
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) mu[b * L + a] = E[0] * a * h + E[1] * b * h;
  solver::Field lap;
  solver::laplacian(mu, L, h, lap);
  EXPECT_GT(lap.abs().maxCoeff(), 10.0);  // the seam's jump (E L / h = 56 and 104)
  solver::add_image_source(lap.data(), L, h, E, 1.0);
  EXPECT_LT(lap.abs().maxCoeff(), 1e-11);
  solver::Field zero = solver::Field::Zero(L * L);
  solver::add_image_source(zero.data(), L, h, E, 0.01);
  EXPECT_LT(std::abs(zero.sum()), 1e-12);  // it adds no mass
}

TEST(PatchImages, FieldIsMinusHalfTheMomentOverThePatchAreaLessTheBoxs) {
  // A unit of phi moved by 5 points along x and -2 along y: first moment
  // (5, -2) h^3, wherever it starts.
  const int L = 40;
  for (const auto& [a, b] : {std::pair{0, 2}, std::pair{17, 10}, std::pair{30, 39}}) {
    solver::Field d = solver::Field::Zero(L * L);
    d[b * L + a] -= 1.0;
    d[(b - 2) * L + a + 5] += 1.0;
    const auto m = solver::first_moment(d, L, 0.3);
    EXPECT_NEAR(m[0], 5 * 0.027, 1e-12);
    EXPECT_NEAR(m[1], -2 * 0.027, 1e-12);
  }
  // In a square box: -p (1/(L h)^2 - 1/(lx ly)) / 2, here a 12 x 12 patch in
  // a 30 x 30 box.
  const io::Grid square{100, 100, 0.3, true};
  const auto e = solver::image_field({2.0, -4.0}, L, square);
  const double k = -0.5 * (1.0 / (12.0 * 12.0) - 1.0 / (30.0 * 30.0));
  EXPECT_NEAR(e[0], 2.0 * k, 1e-12);
  EXPECT_NEAR(e[1], -4.0 * k, 1e-12);
  const io::Grid whole{40, 40, 0.3, true};  // the patch covers the box: no correction
  const auto none = solver::image_field({2.0, -4.0}, L, whole);
  EXPECT_EQ(none[0], 0.0);
  EXPECT_EQ(none[1], 0.0);
}

TEST(PatchImages, TaperedOffAsTheCellNearsTheSeam) {
  // A block of phi = 1 on a 64-point patch, its edge `gap` points from the
  // patch's edge: 1 at 8 points (L/8) or more, 0 at 4 (L/16) or fewer, linear
  // between.
  const int L = 64;
  for (const auto& [gap, want] : {std::pair{30, 1.0}, std::pair{8, 1.0}, std::pair{6, 0.5}, std::pair{5, 0.25},
                                  std::pair{4, 0.0}, std::pair{1, 0.0}}) {
    solver::Field phi = solver::Field::Constant(L * L, -1.0);
    for (int b = 30; b < 34; ++b)
      for (int a = gap; a < 34; ++a) phi[b * L + a] = 1.0;
    EXPECT_NEAR(solver::seam_taper(phi, L), want, 1e-12) << gap;
  }
  EXPECT_EQ(solver::seam_taper(solver::Field::Constant(L * L, -1.0), L), 0.0);  // no cell
  // numerics.image_taper: whole from the given distance (here 5 points), 0 at
  // half of it, whatever the patch side.
  for (const auto& [gap, want] : {std::pair{5, 1.0}, std::pair{4, 0.6}, std::pair{3, 0.2}, std::pair{2, 0.0}}) {
    solver::Field phi = solver::Field::Constant(L * L, -1.0);
    for (int b = 30; b < 34; ++b)
      for (int a = gap; a < 34; ++a) phi[b * L + a] = 1.0;
    EXPECT_NEAR(solver::seam_taper(phi, L, 5.0), want, 1e-12) << gap;
  }
}

TEST(PatchImages, LatticeQuadraticMatchesASpectralGreensFunction) {
  // alpha_x - alpha_y of a 2 x 1 and a 3 x 1 lattice: -0.27348 and -0.35628
  // from a quadratic fit of G(r, 0) - G(0, r) over r = 0.04-0.19, G the
  // periodic Green's function summed as a Fourier series on a 2048-point grid
  // (numpy, independent of this code); alpha_x + alpha_y = 1 / (2 a b).
  for (const auto& [a, b, diff] : {std::tuple{2.0, 1.0, -0.27348}, std::tuple{3.0, 1.0, -0.35628}}) {
    const auto q = solver::lattice_quadratic(a, b);
    EXPECT_NEAR(q[0] - q[1], diff, 2e-3 * std::abs(diff)) << a << " x " << b;
    EXPECT_NEAR(q[0] + q[1], 1.0 / (2 * a * b), 1e-14);
    const auto t = solver::lattice_quadratic(b, a);  // the transposed lattice
    EXPECT_NEAR(t[0], q[1], 1e-14);
    EXPECT_NEAR(t[1], q[0], 1e-14);
  }
  const auto sq = solver::lattice_quadratic(5.0, 5.0);
  EXPECT_NEAR(sq[0], 0.01, 1e-14);  // 1 / (4 a^2)
  EXPECT_NEAR(sq[1], 0.01, 1e-14);
}

namespace {
// Nine cells of the random model (v0 = 2.4, seed 3) in a 28.8 x 28.8 box on a
// coarse grid (h = eps = 0.3, 96 points), 0.5 of relaxation, to t = 2: their
// centres at t = 2, and the largest relative change of a cell's integral of phi.
struct Positions {
  std::vector<std::array<double, 2>> com;
  double mass_change = 0;
};
Positions nine_cells(int patch, bool correction) {
  const std::vector<std::string> set = {"domain.lx=28.8", "domain.ly=28.8", "numerics.h=0.3", "physics.eps=0.3", "physics.v0=2.4", "run.seed=3",
       "init.n_cells=9", "init.relax_time=0.5", fmt::format("numerics.patch_size={}", patch),
       fmt::format("numerics.image_correction=\"{}\"", correction ? "on" : "off")};
  const auto p = io::load_params(solver::solver_parameters(), "", set);
  solver::Simulation sim(p);
  sim.relax(0.5);
  std::vector<double> m0;
  for (const auto& c : sim.cells()) m0.push_back(c.patch.phi.sum());
  sim.advance_to(2.0);
  Positions r;
  for (int i = 0; i < sim.n_cells(); ++i) {
    r.com.push_back(sim.cells()[i].com);
    r.mass_change = std::max(r.mass_change, std::abs(sim.cells()[i].patch.phi.sum() / m0[i] - 1));
  }
  return r;
}
double mean_distance(const Positions& a, const Positions& b) {
  const double lx = 28.8;
  double s = 0;
  for (std::size_t i = 0; i < a.com.size(); ++i) {
    double dx = a.com[i][0] - b.com[i][0], dy = a.com[i][1] - b.com[i][1];
    dx -= lx * std::round(dx / lx);
    dy -= lx * std::round(dy / lx);
    s += std::hypot(dx, dy);
  }
  return s / double(a.com.size());
}
}  // namespace

TEST(PatchImages, SmallerPatchesMoveTheCellsAsTheWholeBoxDoes) {
  // The 96-point patch is the whole box (the correction is then zero:
  // FieldIsMinusHalfTheMomentOverThePatchAreaLessTheBoxs). 64-point patches hold 44 % of the
  // box; the cells' radius is 5.1, 0.27 of the patch side.
  const Positions whole = nine_cells(96, true);
  const Positions corrected = nine_cells(64, true), periodic = nine_cells(64, false);
  const double dc = mean_distance(corrected, whole), dp = mean_distance(periodic, whole);
  std::printf("mean centre distance to the whole box at t = 2: corrected %.4f, patch's own images %.4f\n", dc, dp);
  EXPECT_LT(dc, 0.05);      // measured 0.032 (0.6 % of the radius)
  EXPECT_GT(dp, 3.0 * dc);  // measured 0.156
  EXPECT_LT(corrected.mass_change, 1e-10);
}

TEST(PatchImages, OffByDefault) {
  // The correction is an option (docs/numerics.md: in long runs it let a
  // stretched cell grow to most of the box); "on" turns it on for every model.
  for (const auto& [setting, want] : {std::pair{"", false}, std::pair{"on", true}, std::pair{"off", false}}) {
    std::vector<std::string> set = {"init.n_cells=4", "domain.lx=12", "domain.ly=12", "numerics.patch_size=64"};
    if (*setting) set.push_back(fmt::format("numerics.image_correction=\"{}\"", setting));
    const solver::Simulation sim(io::load_params(solver::solver_parameters(), "", set));
    EXPECT_EQ(sim.config().image_correction, want) << setting;
  }
}
