// Nematic model on a single cell: tr Q^2 inside relaxes to its equilibrium
// value phi = 1 (from d_t q = (1/Ne)(c_n phi - 2 c_n (q1^2 + q2^2)) q = 0);
// anchoring gamma > 0 makes the director tangential to the boundary.
#include <gtest/gtest.h>

#include <cmath>

#include "model_helpers.hpp"
#include "models/stencils.hpp"

using namespace cellfield;

namespace {

solver::Simulation nematic_cell(double gamma, const std::string& init) {
  // Radius 5 (the paper's r ~ 5.4), well above Q's coherence length sqrt(1/c_n) = 1.
  auto p = test::small_params({"domain.lx=16", "domain.ly=16", "numerics.patch_size=96", "init.n_cells=1",
                               "init.radius=5", "model.name=\"nematic\"", "physics.v0=0", "numerics.tau=0.005",
                               fmt::format("nematic.gamma={}", gamma), "nematic.init=\"" + init + "\"", "run.seed=5"});
  return solver::Simulation(p, test::discs(p, {{8.0, 8.0, 5.0}}));
}

// <cos^2> of the angle between the director and the boundary normal, over the
// interface (|phi| < 0.8), weighted by |grad phi|^2 and by the order s = |q|.
double normal_alignment(const solver::Simulation& sim) {
  const auto& c = sim.cells()[0];
  const int L = sim.config().patch;
  const double h = sim.config().grid.h;
  solver::Field gx, gy;
  solver::stencil::dx(c.patch.phi, L, h, gx);
  solver::stencil::dy(c.patch.phi, L, h, gy);
  double sw = 0, sc = 0;
  for (int k = 0; k < L * L; ++k) {
    if (std::abs(c.patch.phi[k]) > 0.8) continue;
    const double g2 = gx[k] * gx[k] + gy[k] * gy[k];
    const double s = std::hypot(c.fields[0][k], c.fields[1][k]);
    if (g2 <= 0 || s <= 0) continue;
    const double ang = 0.5 * std::atan2(c.fields[1][k], c.fields[0][k]);
    const double cn = (std::cos(ang) * gx[k] + std::sin(ang) * gy[k]) / std::sqrt(g2);
    sw += g2 * s;
    sc += g2 * s * cn * cn;
  }
  return sc / sw;
}

}  // namespace

TEST(Nematic, TraceQSquaredRelaxesToEquilibrium) {
  auto sim = nematic_cell(0.0, "direction");
  for (int s = 0; s < 1600; ++s) sim.step();  // t = 8
  const auto& c = sim.cells()[0];
  const auto& g = sim.config().grid;
  const solver::Field trq2 = 2.0 * (c.fields[0].square() + c.fields[1].square());
  auto radius = [&](Eigen::Index k) {
    const int L = c.patch.size();
    return std::hypot(c.patch.x(int(k % L), g) - c.com[0], c.patch.y(int(k / L), g) - c.com[1]);
  };
  // Equilibrium tr Q^2 = phi (bulk), inside: within 2.5 of the centre.
  const double in = test::mean_where(c, trq2, [&](double, Eigen::Index k) { return radius(k) < 2.5; });
  const double phi_in = test::mean_where(c, c.patch.phi, [&](double, Eigen::Index k) { return radius(k) < 2.5; });
  std::printf("nematic: mean tr Q^2 (r < 2.5) = %.4f, mean phi there = %.4f\n", in, phi_in);
  EXPECT_NEAR(in, phi_in, 0.05);
  const double out = test::mean_where(c, trq2, [&](double, Eigen::Index k) { return radius(k) > 9.0; });
  EXPECT_LT(out, 1e-3);
}

TEST(Nematic, PositiveAnchoringMakesDirectorTangential) {
  // From noise, gamma = 0.1 (the paper's) against the isotropic 1/2 and the
  // opposite anchoring gamma = -0.1 (director normal).
  auto tang = nematic_cell(0.1, "noise");
  auto norm = nematic_cell(-0.1, "noise");
  for (int s = 0; s < 1200; ++s) {
    tang.step();
    norm.step();
  }
  const double t = normal_alignment(tang), n = normal_alignment(norm);
  std::printf("nematic: <cos^2(director, normal)> at the boundary: gamma = 0.1: %.3f, gamma = -0.1: %.3f\n", t, n);
  EXPECT_LT(t, 0.2);
  EXPECT_GT(n, 0.8);
}
