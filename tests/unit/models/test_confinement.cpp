// Confinement: cells start inside the wall and never leave it, at the paper's
// highest activity of each model; the paper's circle holds its 106 cells.
#include <gtest/gtest.h>

#include <cmath>

#include "model_helpers.hpp"
#include "cellfield/io/label_image.hpp"
#include "terms/confinement.hpp"

using namespace cellfield;

namespace {

// Largest phi of any cell at a grid point outside the wall.
double max_phi_outside(const solver::Simulation& sim, const std::vector<unsigned char>& allowed) {
  const auto& g = sim.config().grid;
  double worst = -1.0;
  for (const auto& c : sim.cells()) {
    const int L = c.patch.size();
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a)
        if (!allowed[std::size_t(c.patch.global_y(b, g)) * g.nx + c.patch.global_x(a, g)])
          worst = std::max(worst, c.patch.phi[b * L + a]);
  }
  return worst;
}

// tau from docs/models.md: the confinement's implicit damping (S + 2/(eps Ca) +
// c_co ~ 3500) asks for tau v0 max|v_i| <= 0.001.
void run_confined(const std::string& model, double v0, const std::string& shape, double tau, double t,
                  double packing = 0.9, const std::string& init_shape = "clipped") {
  auto p = test::small_params({"domain.lx=21", "domain.ly=21", "init.n_cells=6", "model.name=\"" + model + "\"",
                               fmt::format("physics.v0={}", v0), fmt::format("numerics.tau={}", tau),
                               "domain.confinement=\"" + shape + "\"", "confinement.radius=8",
                               // The clipped start fills the circle: a cell from its centre to the wall.
                               "numerics.patch_size=80",
                               // At most 2000 relaxation steps (the smallest steps would make it the cost).
                               fmt::format("init.relax_time={}", std::min(0.2, 2000 * tau)), "polar.init_magnitude=1",
                               fmt::format("init.packing={}", packing), "nematic.init_magnitude=0.7",
                               "nematic.init=\"noise\"", "init.shape=\"" + init_shape + "\""});
  solver::Simulation sim(p);
  const auto allowed = sim.layout().allowed;
  ASSERT_EQ(allowed.size(), std::size_t(sim.config().grid.size()));
  EXPECT_LT(max_phi_outside(sim, allowed), 0.0) << "initial condition";
  sim.relax(sim.config().relax_time);
  double worst = max_phi_outside(sim, allowed);
  const long steps = std::lround(t / tau);
  for (long s = 0; s < steps; ++s) {
    sim.step();
    if (s % 10 == 9) worst = std::max(worst, max_phi_outside(sim, allowed));
  }
  double speed = 0;
  for (const auto& c : sim.cells()) speed += std::hypot(c.velocity[0], c.velocity[1]) / sim.n_cells();
  std::printf(
      "%s in a %s, v0 = %g, tau = %g, t = %g: max phi outside the wall = %.3f, mean cell speed at the end %.3f\n",
      model.c_str(), shape.c_str(), v0, tau, t, worst, speed);
  EXPECT_LT(worst, 0.0) << model;
}

}  // namespace

TEST(Confinement, RandomStaysInsideCircle) { run_confined("random", 3.6, "circle", 0.00025, 1.5); }
// From the disc start: from the clipped (covering) start the elongation model
// runs away before t = 0.1 (mean cell speed 63 at the end, docs/models.md, "The
// monolayer runs away") and its cells cross the wall.
TEST(Confinement, ElongationStaysInsideCircle) { run_confined("elongation", 3.0, "circle", 0.00002, 0.1, 0.9, "disc"); }
TEST(Confinement, PolarStaysInsideCircle) { run_confined("polar", 3.6, "circle", 0.00025, 1.5); }
TEST(Confinement, NematicStaysInsideCircle) { run_confined("nematic", 30.0, "circle", 0.00005, 0.25); }
TEST(Confinement, RandomStaysInsideSquare) { run_confined("random", 3.6, "square", 0.00025, 1.5, 0.7); }

TEST(Confinement, PaperCircleHolds106Cells) {
  // The disc start: 106 discs of the packing's radius, each inside the wall.
  auto p =
      io::load_params(solver::solver_parameters(), "",
                      {"domain.confinement=\"circle\"", "init.n_cells=106", "init.packing=0.9", "init.shape=\"disc\""});
  const auto cfg = solver::SimConfig::from(p);
  EXPECT_NEAR(cfg.confinement.area, M_PI * 50 * 50, 0.01 * M_PI * 50 * 50);
  const auto discs = solver::initial_discs(cfg);
  ASSERT_EQ(discs.size(), 106u);
  for (const auto& d : discs) EXPECT_LE(std::hypot(d.x - 50, d.y - 50), 50 - d.r + 1e-9);
  std::printf("paper circle: 106 discs of radius %.3f (packing %.3f)\n", cfg.radius,
              106 * M_PI * cfg.radius * cfg.radius / cfg.confinement.area);
}

TEST(Confinement, ClippedStartFillsThePaperCircle) {
  // The default start (clipped cells, packing_target = covered) in the
  // paper's circle: the cells' phi > 0 covers init.packing of the inside to
  // within 0.5 % of it, no point lies in two cells, none within 4 eps of the
  // wall or outside it, and the relaxed lattice gives the cells about one
  // area: largest / smallest below 1.4 (measured 1.32; the unrelaxed
  // lattice's outer ring held cells of up to twice the interior's, 2.13).
  auto p = io::load_params(solver::solver_parameters(), "",
                           {"domain.confinement=\"circle\"", "init.n_cells=106", "init.packing=0.9"});
  const auto cfg = solver::SimConfig::from(p);
  const auto cells = solver::make_initial_cells(solver::initial_discs(cfg), cfg);
  ASSERT_EQ(cells.size(), 106u);
  const auto wall = solver::confinement_distance(cfg);
  const auto& g = cfg.grid;
  std::vector<int> count(std::size_t(g.size()), 0);
  double amin = 1e300, amax = 0, nearest_wall = -1e300;
  for (const auto& c : cells) {
    const int L = c.patch.size();
    long n = 0;
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a) {
        if (!(c.patch.phi[b * L + a] > 0)) continue;
        const std::size_t k = std::size_t(c.patch.global_y(b, g)) * g.nx + c.patch.global_x(a, g);
        ++count[k];
        nearest_wall = std::max(nearest_wall, wall[k]);
        ++n;
      }
    amin = std::min(amin, double(n));
    amax = std::max(amax, double(n));
  }
  long inside = 0, covered = 0, twice = 0;
  for (std::size_t k = 0; k < count.size(); ++k) {
    if (wall[k] < 0) ++inside;
    covered += count[k] >= 1;
    twice += count[k] >= 2;
  }
  const double fraction = double(covered) / double(inside);
  std::printf("paper circle, clipped start: covered %.4f of the inside, areas %g-%g points, closest to the wall %.3f\n",
              fraction, amin, amax, nearest_wall);
  EXPECT_NEAR(fraction, 0.9, 0.005);
  EXPECT_EQ(twice, 0);
  EXPECT_LE(nearest_wall, -4 * cfg.eps + 1e-9);
  EXPECT_LT(amax / amin, 1.4);
}

TEST(Confinement, MaskImageGivesTheSignedDistanceOfItsShape) {
  // A disc of radius 7 rasterised into a PNG (at twice the grid's resolution)
  // against the analytic circle: the distance transform agrees within a grid
  // spacing wherever it matters (|d| < 3).
  auto pc = test::small_params({"domain.lx=21", "domain.ly=21", "domain.confinement=\"circle\"", "confinement.radius=7",
                                "init.n_cells=2", "init.radius=3"});
  const auto cfg_c = solver::SimConfig::from(pc);
  io::LabelImage img;
  img.nx = img.ny = 2 * cfg_c.grid.nx;
  img.labels.resize(std::size_t(img.nx) * img.ny);
  const double ph = cfg_c.grid.lx() / img.nx;
  for (int y = 0; y < img.ny; ++y)
    for (int x = 0; x < img.nx; ++x)
      img.labels[std::size_t(y) * img.nx + x] = std::hypot((x + 0.5) * ph - 10.5, (y + 0.5) * ph - 10.5) < 7 ? 255 : 0;
  const std::string path = ::testing::TempDir() + "/cellfield_mask_circle.png";
  io::write_label_png(path, img, 8);
  auto pm = test::small_params({"domain.lx=21", "domain.ly=21", "domain.confinement=\"mask\"",
                                "confinement.mask=\"" + path + "\"", "init.n_cells=2", "init.radius=2.5"});
  const auto cfg_m = solver::SimConfig::from(pm);
  const auto dm = solver::confinement_distance(cfg_m);
  const auto& g = cfg_m.grid;
  double worst = 0;
  for (int y = 0; y < g.ny; ++y)
    for (int x = 0; x < g.nx; ++x) {
      const double exact = std::hypot(x * g.h - 10.5, y * g.h - 10.5) - 7.0;
      if (std::abs(exact) < 3.0) worst = std::max(worst, std::abs(dm[std::size_t(y) * g.nx + x] - exact));
    }
  EXPECT_LT(worst, g.h);
  EXPECT_NEAR(cfg_m.confinement.area, M_PI * 49, 0.03 * M_PI * 49);
  // And it confines: the initial discs lie inside.
  for (const auto& d : solver::initial_discs(cfg_m)) EXPECT_LE(std::hypot(d.x - 10.5, d.y - 10.5), 7 - d.r + g.h);
}
