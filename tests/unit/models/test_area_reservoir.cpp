// The cells' area and the patch as a reservoir (docs/models.md, "Area"): two
// cells driven head-on in a 24 x 24 box, with 112-point patches and with
// 160-point patches, which cover the whole box (the model with one field per
// cell on the whole domain). Without the area term the whole-domain cells lose
// a fifth of their area in 1.5 time units and the result depends on the patch;
// with the default area term each cell keeps its area within 2 % and the two
// patch sizes agree.
#include <gtest/gtest.h>

#include <cmath>

#include "cellfield/solver/initial_conditions.hpp"
#include "model_helpers.hpp"
#include "terms/area.hpp"

using namespace cellfield;

namespace {

struct HeadOn {
  double d_min, worst_area_change;
};

HeadOn head_on(int patch, const std::string& ar, bool images = false) {
  std::vector<std::string> set = {"domain.lx=24",   "domain.ly=24",    fmt::format("numerics.patch_size={}", patch),
                                  "init.n_cells=2", "init.radius=2.8", "init.relax_time=0",
                                  "random.D_r=0",   "physics.v0=2.4",  "run.t_end=1.5"};
  if (!ar.empty()) set.push_back("physics.Ar=" + ar);
  if (images) set.push_back("numerics.image_correction=\"on\"");
  const auto p = io::load_params(solver::solver_parameters(), "", set);  // defaults otherwise
  auto cells = test::discs(p, {{9.0, 12.0, 2.8}, {15.0, 12.0, 2.8}});
  cells[0].theta = 0.0;
  cells[1].theta = M_PI;
  solver::Simulation sim(p, cells);
  const double h2 = sim.config().grid.h * sim.config().grid.h;
  auto area = [&](const solver::CellState& c) { return double((c.patch.phi > 0).count()) * h2; };
  const double a0[2] = {area(sim.cells()[0]), area(sim.cells()[1])};
  HeadOn r{1e9, 0.0};
  for (int k = 1; k <= 30; ++k) {
    sim.advance_to(0.05 * k);
    const auto &a = sim.cells()[0].com, &b = sim.cells()[1].com;
    r.d_min = std::min(r.d_min, std::hypot(a[0] - b[0], a[1] - b[1]));
    for (int i = 0; i < 2; ++i)
      r.worst_area_change = std::max(r.worst_area_change, std::abs(area(sim.cells()[i]) / a0[i] - 1));
  }
  return r;
}

}  // namespace

TEST(AreaReservoir, DefaultKeepsTheAreaWhateverThePatch) {
  const HeadOn whole = head_on(160, ""), part = head_on(112, "");
  std::printf("default: d_min %.4f (whole box) %.4f (112); worst area change %.4f %.4f\n", whole.d_min, part.d_min,
              whole.worst_area_change, part.worst_area_change);
  EXPECT_LT(whole.worst_area_change, 0.02);                            // measured 0.0101
  EXPECT_LT(part.worst_area_change, 0.02);                             // measured 0.0091
  EXPECT_LT(std::abs(part.d_min - whole.d_min) / whole.d_min, 0.015);  // measured 0.6 %
  // With the patch's periodic images corrected the two agree to 0.03 %.
  const HeadOn corrected = head_on(112, "", true);
  std::printf("images corrected: d_min %.4f (112)\n", corrected.d_min);
  EXPECT_LT(std::abs(corrected.d_min - whole.d_min) / whole.d_min, 0.002);

  // The model as written (no area term): the whole-domain cells lose ~20 %.
  const HeadOn bare = head_on(160, "0");
  std::printf("Ar = 0: d_min %.4f, worst area change %.4f\n", bare.d_min, bare.worst_area_change);
  EXPECT_GT(bare.worst_area_change, 0.10);  // measured 0.216
}

TEST(AreaReservoir, ClippedCellsTargetTheirDiscsArea) {
  // init.area_target = disc: the target of a clipped lattice cell is its uncut
  // disc's smooth area (about pi r^2), the packing's share of the box; "start"
  // (default) keeps the clipped cell's own area.
  for (const std::string target : {"disc", "start"}) {
    const auto p = io::load_params(solver::solver_parameters(), "",
                                   {"domain.lx=24", "domain.ly=24", "numerics.patch_size=96", "init.n_cells=9",
                                    "init.packing=0.9", "init.packing_target=\"discs\"", "init.relax_time=0",
                                    "init.area_target=\"" + target + "\""});
    const auto cfg = solver::SimConfig::from(p);
    const auto discs = solver::initial_discs(cfg);
    solver::Simulation sim(p, solver::make_initial_cells(discs, cfg));
    double sum0 = 0;
    for (int i = 0; i < sim.n_cells(); ++i) {
      const auto& c = sim.cells()[i];
      const double clipped = solver::smooth_area(c.patch.phi, cfg.grid.h), disc = M_PI * discs[i].r * discs[i].r;
      if (target == "disc") {
        EXPECT_NEAR(c.area0, disc, 0.01 * disc) << "cell " << i;
        EXPECT_GT(c.area0, clipped * 1.01) << "cell " << i;  // the clip took more than 1 %
      } else {
        EXPECT_DOUBLE_EQ(c.area0, clipped) << "cell " << i;
      }
      sum0 += c.area0;
    }
    if (target == "disc") {
      EXPECT_NEAR(sum0 / (24.0 * 24.0), 0.9, 0.009);  // the packing
    }
  }
}
