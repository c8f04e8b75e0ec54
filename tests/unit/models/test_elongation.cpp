// Elongation model: the shape tensor's positive-eigenvalue eigenvector is the
// long axis; a mirror-symmetric arrangement gives zero velocity; the phit-built
// tensor is a quarter of the phi-built one; elongation.sign = "minus" negates
// the drive; elongation.passive_mobility adds the force of the repulsion.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cmath>
#include <string>
#include <vector>

#include "model_helpers.hpp"

using namespace cellfield;

namespace {

io::Params elongation_params(int n, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> set = {fmt::format("init.n_cells={}", n), "init.radius=2.5", "model.name=\"elongation\"",
                                  "physics.v0=1", "numerics.tau=0.001"};
  set.insert(set.end(), extra.begin(), extra.end());
  return test::small_params(set);
}

// Two ellipses side by side, the first shifted by (dx, dy).
std::vector<solver::CellState> ellipse_pair(const solver::SimConfig& cfg, double dx = 0, double dy = 0) {
  const double h = cfg.grid.h;
  return {test::ellipse_cell(cfg, 40 * h + dx, 40 * h + dy, 2.8, 1.8, M_PI / 2),
          test::ellipse_cell(cfg, 16 * h, 40 * h, 2.4, 1.6, 0.3)};
}

// The pair with one more setting: the first cell's shape tensor (S11, S12) at
// the start and its drive after one step.
struct PairDrive {
  std::array<double, 2> s, v;
};
PairDrive pair_drive(const std::string& setting) {
  const auto p = elongation_params(2, {setting});
  solver::Simulation sim(p, ellipse_pair(solver::SimConfig::from(p)));
  const auto f = sim.frame();
  PairDrive out;
  out.s = {f.cells[0].scalars.at("S11"), f.cells[0].scalars.at("S12")};
  sim.step();
  out.v = sim.cells()[0].polarity;
  return out;
}

}  // namespace

TEST(Elongation, ShapeTensorEigenvectorIsTheLongAxis) {
  const auto p = elongation_params(1);
  const auto cfg = solver::SimConfig::from(p);
  for (double angle : {0.0, 0.4, 1.2, -0.7, 2.0}) {
    solver::Simulation sim(p, {test::ellipse_cell(cfg, 6.0, 6.0, 3.6, 2.4, angle)});
    const auto f = sim.frame();
    const double s11 = f.cells[0].scalars.at("S11"), s12 = f.cells[0].scalars.at("S12");
    // Eigenvalues +-sqrt(S11^2 + S12^2); the positive one's eigenvector is at
    // half the angle of (S11, S12).
    const double axis = 0.5 * std::atan2(s12, s11);
    double diff = std::remainder(axis - angle, M_PI);
    EXPECT_LT(std::abs(diff), 0.03) << "ellipse at " << angle << ": S = (" << s11 << ", " << s12 << ")";
    EXPECT_GT(std::hypot(s11, s12), 1.0);
  }
  // A disc: S vanishes up to the grid's anisotropy.
  solver::Simulation disc(p, test::discs(p, {{6.0, 6.0, 3.0}}));
  const auto f = disc.frame();
  EXPECT_LT(std::hypot(f.cells[0].scalars.at("S11"), f.cells[0].scalars.at("S12")), 0.02);
}

TEST(Elongation, MirrorSymmetricArrangementHasZeroVelocity) {
  // A cell elongated along y between two mirror-image neighbours elongated
  // along x; centres on grid points, symmetric about x = 6 and y = 6.
  const auto p = elongation_params(3);
  const auto cfg = solver::SimConfig::from(p);
  const double h = cfg.grid.h, xc = 40 * h, yc = 40 * h, dx = 24 * h;
  std::vector<solver::CellState> cells = {test::ellipse_cell(cfg, xc, yc, 2.8, 1.8, M_PI / 2),
                                          test::ellipse_cell(cfg, xc - dx, yc, 2.4, 1.6, 0.0),
                                          test::ellipse_cell(cfg, xc + dx, yc, 2.4, 1.6, 0.0)};
  solver::Simulation sim(p, std::move(cells));
  sim.step();
  const auto& v0 = sim.cells()[0].polarity;
  const auto& v1 = sim.cells()[1].polarity;
  const auto& v2 = sim.cells()[2].polarity;
  std::printf("elongation: v = (%.3g, %.3g), (%.3g, %.3g), (%.3g, %.3g)\n", v0[0], v0[1], v1[0], v1[1], v2[0], v2[1]);
  const double scale = std::hypot(v1[0], v1[1]);
  EXPECT_GT(scale, 1e-3);  // the side cells are driven
  EXPECT_LT(std::hypot(v0[0], v0[1]), 1e-8 * scale);
  EXPECT_NEAR(v1[0], -v2[0], 1e-8 * scale);
  EXPECT_LT(std::abs(v1[1]) + std::abs(v2[1]), 1e-8 * scale);
  // Breaking the symmetry (drop one neighbour) drives the middle cell.
  std::vector<solver::CellState> two = {test::ellipse_cell(cfg, xc, yc, 2.8, 1.8, M_PI / 2),
                                        test::ellipse_cell(cfg, xc - dx, yc, 2.4, 1.6, 0.0)};
  solver::Simulation asym(elongation_params(2), std::move(two));
  asym.step();
  EXPECT_GT(std::abs(asym.cells()[0].polarity[0]), 1e-3 * scale);
}

TEST(Elongation, ShapeFieldPhitIsAQuarterOfPhi) {
  // S_i built from phit = (1 + phi)/2 has half the gradients, so a quarter of
  // the tensor, and the velocity (linear in the S of the neighbours) a quarter too.
  const auto phi = pair_drive("elongation.shape_field=\"phi\""), phit = pair_drive("elongation.shape_field=\"phit\"");
  const auto &s_phi = phi.s, &v_phi = phi.v, &s_phit = phit.s, &v_phit = phit.v;
  ASSERT_GT(std::hypot(v_phi[0], v_phi[1]), 1e-3);  // the cell is driven
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(s_phit[k], 0.25 * s_phi[k], 1e-12 * std::abs(s_phi[k]) + 1e-15);
    EXPECT_NEAR(v_phit[k], 0.25 * v_phi[k], 1e-12 * std::hypot(v_phi[0], v_phi[1]));
  }
}

TEST(Elongation, SignMinusReversesTheDrive) {
  // elongation.sign = "minus" drives a cell with -int phit_i div S: on the same
  // start the first drive is the paper's sign's, negated.
  const auto plus = pair_drive("elongation.sign=\"plus\"").v, minus = pair_drive("elongation.sign=\"minus\"").v;
  const double scale = std::hypot(plus[0], plus[1]);
  ASSERT_GT(scale, 1e-3);  // the cell is driven
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(minus[k], -plus[k], 1e-9 * scale);
}

TEST(Elongation, PassiveMobilityAddsTheRepulsionForce) {
  // elongation.passive_mobility = m adds m F / v0 to the drive, F the force of
  // the neighbour's repulsion on the cell: minus the derivative of the
  // interaction energy for a translation of the cell, here a centred finite
  // difference of the energy of analytically shifted starts. The drive is read
  // after one step of 0.001 (its change over that step is far below the force).
  // The force takes central differences of phi, the energy's derivative the
  // exact gradient of the shifted start; on this grid (h = eps) the two differ by
  // 8 % (x) and 0.5 % (y) of |F| (measured), hence the tolerance of 10 % of |F|:
  // a lost factor or sign is far outside it.
  const double m = 0.01;  // small: the cell moves by m F tau ~ 1e-3 of a grid spacing in the step
  const auto with = pair_drive(fmt::format("elongation.passive_mobility={}", m)).v;
  const auto without = pair_drive("elongation.passive_mobility=0").v;
  const auto p = elongation_params(2);
  const auto cfg = solver::SimConfig::from(p);
  const double h = cfg.grid.h, d = 0.05 * h;
  auto energy = [&](double dx, double dy) {
    solver::Simulation sim(p, ellipse_pair(cfg, dx, dy));
    return sim.frame().energy.at("interaction");
  };
  const std::array<double, 2> force = {-(energy(d, 0) - energy(-d, 0)) / (2 * d),
                                       -(energy(0, d) - energy(0, -d)) / (2 * d)};
  const double size = std::hypot(force[0], force[1]);
  ASSERT_GT(size, 1.0);  // the two cells press on each other
  for (int k = 0; k < 2; ++k) {
    std::printf("component %d: passive term %.4f, -dE/dX %.4f\n", k, (with[k] - without[k]) / m, force[k]);
    EXPECT_NEAR((with[k] - without[k]) / m, force[k], 0.1 * size) << "component " << k;  // v0 = 1
  }
}
