// The implicit scheme (docs/numerics.md, "The implicit step"): exact
// conservation, energy decrease without activity, output times hit exactly, the
// step control, and agreement with a converged reference where the stabilized
// step at its old default is far off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <omp.h>

#include "cellfield/solver/rng.hpp"
#include "sim_helpers.hpp"

using namespace cellfield;

namespace {
io::Params implicit_params(std::vector<std::string> set) {
  set.insert(set.begin(), "numerics.scheme=\"implicit\"");
  return test::small_params(set);
}

// Two cells of radius 2.8, centres 6 apart, driven head-on (D_r = 0) in a
// 24 x 12 box with 80-point patches; the closest centre distance sampled every
// 0.05 over 1.5 time units.
double head_on_distance(std::vector<std::string> set) {
  set.insert(set.end(), {"domain.lx=24", "domain.ly=12", "numerics.patch_size=80", "init.n_cells=2", "init.radius=2.8",
                         "physics.v0=2.4", "random.D_r=0", "run.t_end=1.5"});
  auto p = test::small_params(set);
  auto cells = test::discs(p, {{9.0, 6.0, 2.8}, {15.0, 6.0, 2.8}});
  cells[0].theta = 0.0;
  cells[1].theta = M_PI;
  solver::Simulation sim(p, cells);
  double d = 1e9;
  for (int k = 1; k <= 30; ++k) {
    sim.advance_to(0.05 * k);
    const auto &a = sim.cells()[0].com, &b = sim.cells()[1].com;
    d = std::min(d, std::hypot(a[0] - b[0], a[1] - b[1]));
  }
  return d;
}
}  // namespace

TEST(Implicit, ConservesEachCellsIntegralExactly) {
  for (const std::string pre : {"fft", "multigrid"})
  for (const std::string model : {"random", "polar"}) {
    SCOPED_TRACE("preconditioner " + pre);
    auto p = implicit_params({"init.n_cells=3", "physics.v0=2.4", "model.name=\"" + model + "\"",
                              "polar.init_magnitude=1", "numerics.preconditioner=\"" + pre + "\""});
    solver::Simulation sim(p, test::discs(p, {{4.0, 4.0, 2.6}, {8.5, 4.5, 2.6}, {6.0, 9.0, 2.6}}));
    std::vector<double> m0;
    for (const auto& c : sim.cells()) m0.push_back(test::patch_sum(c));
    const auto c0 = sim.cells()[0].com;
    sim.advance_to(1.0);
    EXPECT_DOUBLE_EQ(sim.time(), 1.0);
    for (int i = 0; i < sim.n_cells(); ++i)
      EXPECT_LT(std::abs(test::patch_sum(sim.cells()[i]) - m0[i]) / std::abs(m0[i]), 1e-10) << model << " cell " << i;
    const auto c1 = sim.cells()[0].com;
    EXPECT_GT(std::hypot(c1[0] - c0[0], c1[1] - c0[1]), 0.1) << model;  // it moved
    // Steps far above the old scheme's 0.001 were taken.
    EXPECT_GT(sim.step_stats().tau_max, 0.01) << model;
  }
}

// Patches fitted to each cell (numerics.patch_min) are cut and padded between
// steps. Each array is cut or padded with its own far field, so phi and its
// history phi^{n-1} lose or gain different amounts; the second-order step's
// base, a combination of the two with weights summing to one, would then
// change the cell's integral in every later step. The history is shifted to
// keep its integral's difference from phi's (docs/numerics.md, "Patches below
// numerics.patch_size"), so every step that does not resize a cell keeps that
// cell's integral to 1e-10. (Measured without the shift: up to 7e-4 of the
// integral in the step after a resize, then decaying: 63 cell-steps above
// 1e-10 in this run.) A patch that grows here fills its new points with -1
// (numerics.growth_padding = "rest", the default with patch_min).
TEST(Implicit, FittedPatchesKeepEachCellsIntegralBetweenResizes) {
  auto p = implicit_params({"domain.lx=16", "domain.ly=16", "numerics.patch_size=64", "numerics.patch_min=40",
                            "init.n_cells=3", "init.radius=2.6", "physics.v0=3.6", "physics.Ar=1e-4", "random.D_r=1"});
  solver::Simulation sim(p, test::discs(p, {{4.0, 4.0, 2.6}, {9.5, 4.5, 2.6}, {6.0, 10.0, 2.6}}));
  int resized = 0, grown = 0, checked_after_resize = 0;
  std::vector<int> since(3, 1000);  // steps since the cell's last resize
  double worst = 0;
  while (sim.time() < 1.5) {
    std::vector<int> size;
    std::vector<double> m;
    for (const auto& c : sim.cells()) size.push_back(c.patch.size()), m.push_back(test::patch_sum(c));
    sim.step();
    for (int i = 0; i < 3; ++i) {
      const auto& c = sim.cells()[i];
      if (c.patch.size() != size[i]) {
        ++resized;
        since[i] = 0;
        if (c.patch.size() > size[i]) {
          // numerics.growth_padding = "auto" is "rest" here: the points the
          // patch gained hold -1 (or the far field where that is lower), not
          // the smaller patch's far field just above -1.
          ++grown;
          const int L = c.patch.size();
          double ring = -2;
          for (int q = 0; q < L; ++q)
            ring = std::max({ring, c.patch.phi[q], c.patch.phi[Eigen::Index(L - 1) * L + q],
                             c.patch.phi[Eigen::Index(q) * L], c.patch.phi[Eigen::Index(q) * L + L - 1]});
          EXPECT_LE(ring, -1.0) << "cell " << i << " grown to " << L << " at t = " << sim.time();
        }
        continue;
      }
      const double rel = std::abs(test::patch_sum(c) - m[i]) / std::abs(m[i]);
      worst = std::max(worst, rel);
      EXPECT_LT(rel, 1e-10) << "cell " << i << " at t = " << sim.time() << ", " << since[i]
                            << " steps after its last resize";
      if (++since[i] <= 3) ++checked_after_resize;
    }
  }
  std::printf("%d resizes (%d growths), %d cell-steps checked within 3 steps of one, largest change %.3g\n", resized,
              grown, checked_after_resize, worst);
  EXPECT_GE(resized, 3) << "no cell was resized: the test does not test the resizing";
  EXPECT_GE(grown, 1) << "no cell grew: the test does not test the padding";
  EXPECT_GE(checked_after_resize, 3);
}

TEST(Implicit, EnergyDoesNotIncreaseWithoutActivity) {
  // Gradient flow (v0 = 0): the energy of three relaxing cells (started a little
  // apart) must not grow from one accepted step to the next
  // (tolerance 1e-10 |F| for round-off) with fixed steps of 0.005 solved to
  // 1e-8; with the default adaptive control and a looser one, by at most 1e-4
  // |F| in a step (docs/numerics.md). Re-centrings are excluded as in the
  // stabilized test.
  for (const std::vector<std::string> set :
       {std::vector<std::string>{"numerics.adaptive=false", "numerics.tau=0.005", "numerics.iteration_tol=1e-8",
                                 "numerics.max_iterations=400"},
        std::vector<std::string>{"numerics.error_tol=0.1", "numerics.iteration_tol=1e-3"},
        std::vector<std::string>{}}) {
    auto s = set;
    s.insert(s.end(), {"init.n_cells=3", "physics.v0=0"});
    auto p = implicit_params(s);
    solver::Simulation sim(p, test::discs(p, {{3.5, 3.5, 2.6}, {9.0, 4.0, 2.6}, {6.0, 9.0, 2.6}}));
    double e = sim.total_energy();
    const double e0 = e;
    int increases = 0, steps = 0;
    double worst = 0;
    while (sim.time() < 2.0) {
      std::vector<io::PatchPlacement> before;
      for (const auto& c : sim.cells()) before.push_back(c.patch.placement());
      sim.step();
      ++steps;
      bool moved = false;
      for (int i = 0; i < sim.n_cells(); ++i)
        moved = moved || before[i].ox != sim.cells()[i].patch.placement().ox ||
                before[i].oy != sim.cells()[i].patch.placement().oy;
      const double en = sim.total_energy();
      if (!moved && en > e + 1e-10 * std::abs(e)) ++increases, worst = std::max(worst, (en - e) / std::abs(e));
      e = en;
    }
    if (set.size() == 4) {
      EXPECT_EQ(increases, 0) << "largest relative increase " << worst << " in " << steps << " steps";
    } else {
      // Solved to the control's iteration tolerance (1e-3, 3e-4) with variable
      // BDF2 steps, the energy is not monotone to round-off (docs/numerics.md
      // gives the measured largest increases).
      std::printf("adaptive (%s): %d increases in %d steps, largest %.3g of |F|\n",
                  set.empty() ? "default" : "error_tol 0.1, iteration_tol 1e-3", increases, steps, worst);
      EXPECT_LT(worst, 1e-4) << increases << " increases in " << steps << " steps";
    }
    EXPECT_LT(e, e0 - 1e-3 * std::abs(e0));  // and it did relax
  }
}

TEST(Implicit, HeadOnCollisionAgreesWithConvergedReference) {
  // Reference: the implicit scheme with fixed steps 0.0025 solved to 1e-9; its
  // convergence is shown by the step halved (agreement to 1e-5 relative; the
  // harness, bench/accuracy.py, has the full table). The default control must
  // be within 1 % of it; the stabilized step at its old default 0.001 comes
  // 23 % closer (docs/numerics.md), so the comparison can fail.
  const std::vector<std::string> tight = {"numerics.scheme=\"implicit\"", "numerics.adaptive=false",
                                          "numerics.iteration_tol=1e-9", "numerics.max_iterations=400"};
  auto with = [&](std::vector<std::string> s, const std::string& tau) {
    s.push_back("numerics.tau=" + tau);
    return s;
  };
  const double ref = head_on_distance(with(tight, "0.0025"));
  const double ref2 = head_on_distance(with(tight, "0.00125"));
  EXPECT_LT(std::abs(ref2 - ref) / ref, 1e-4) << ref << " vs " << ref2;
  const double d = head_on_distance({"numerics.scheme=\"implicit\""});
  EXPECT_LT(std::abs(d - ref) / ref, 0.01) << "default control " << d << ", reference " << ref;
  // The multigrid preconditioner: the same fixed point, so the same accuracy.
  const double dm = head_on_distance({"numerics.scheme=\"implicit\"", "numerics.preconditioner=\"multigrid\""});
  EXPECT_LT(std::abs(dm - ref) / ref, 0.01) << "multigrid " << dm << ", reference " << ref;
  const double old = head_on_distance({"numerics.scheme=\"stabilized\"", "numerics.tau=0.001"});
  EXPECT_GT(std::abs(old - ref) / ref, 0.1) << old;
}

TEST(Implicit, LandsExactlyOnRequestedTimesAndControlsTheStep) {
  auto p = implicit_params({"init.n_cells=2", "init.radius=2.6", "physics.v0=2.4", "numerics.tau=0.05"});
  solver::Simulation sim(p, test::discs(p, {{3.5, 6.0, 2.6}, {8.5, 6.0, 2.6}}));
  for (double t : {0.0123, 0.37, 0.5, 1.0}) {
    sim.advance_to(t);
    EXPECT_EQ(sim.time(), t);
  }
  const auto st = sim.step_stats();
  EXPECT_GT(st.steps, 0);
  EXPECT_LE(st.tau_max, 0.05 * (1 + 1e-12));  // never above numerics.tau
  EXPECT_LE(st.tau_min, 1e-3 * (1 + 1e-12));  // started at numerics.tau_start
  // A tighter tolerance takes more, smaller steps over the same interval.
  auto pt = implicit_params({"init.n_cells=2", "init.radius=2.6", "physics.v0=2.4", "numerics.tau=0.05",
                             "numerics.error_tol=0.003", "numerics.iteration_tol=3e-5"});
  solver::Simulation st2(pt, test::discs(pt, {{3.5, 6.0, 2.6}, {8.5, 6.0, 2.6}}));
  st2.advance_to(1.0);
  EXPECT_GT(st2.step_stats().steps, 1.5 * st.steps);
}

TEST(Implicit, CountsTheTriesWhoseIterationDidNotConverge) {
  // With 8 iterations allowed, many tries of a collision cannot converge: they
  // are retried with half the step and counted apart from the tries the error
  // estimate rejected.
  const std::vector<std::string> base{"init.n_cells=2", "init.radius=2.6", "physics.v0=2.4", "numerics.tau=0.05"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), base.begin(), base.end());
    auto p = implicit_params(extra);
    solver::Simulation sim(p, test::discs(p, {{3.5, 6.0, 2.6}, {8.5, 6.0, 2.6}}));
    sim.advance_to(0.5);
    EXPECT_EQ(sim.time(), 0.5);
    return sim.step_stats();
  };
  const auto tight = with({"numerics.max_iterations=8"});
  EXPECT_GT(tight.unconverged, 0);
  EXPECT_LE(tight.unconverged, tight.rejected);
  EXPECT_LE(tight.max_iterations, 8);
  // (measured with the multigrid preconditioner: 33 of 33 rejections
  // unconverged in 196 steps with 8 iterations, 3 of 4 in 22 steps with the
  // default 40; with the FFT solve 42 of 42 in 237 and 19 of 19 in 45)
  const auto normal = with({});
  for (const auto& [name, st] : {std::pair{"8 iterations", tight}, std::pair{"default", normal}})
    std::printf("%s: %ld steps, %ld rejected, %ld unconverged, %ld iterations\n", name, st.steps, st.rejected,
                st.unconverged, st.iterations);
  EXPECT_LE(normal.unconverged, normal.rejected);
  EXPECT_GT(tight.unconverged, 2 * normal.unconverged);
  EXPECT_LT(normal.steps, tight.steps);
}

TEST(Implicit, RelinearizedMultigridReachesTheSameFixedPointInFewerIterations) {
  // numerics.mg_relinearize = 1 evaluates the V-cycle's operator at every
  // iterate instead of once per try at the predictor (docs/numerics.md). The
  // fixed point is the same, so at a fixed step of 0.05 the two must agree to
  // the iteration tolerance, conserve each cell's integral exactly, and the
  // re-linearised map must need fewer iterations (measured on one random cell at
  // v0 = 3.6: 19.1 against 12.8 per step at the harness's tolerance).
  auto run = [](const std::string& every) {
    auto p = implicit_params({"init.n_cells=1", "init.radius=3", "physics.v0=3.6", "domain.lx=16", "domain.ly=16",
                              "numerics.patch_size=80", "numerics.adaptive=false", "numerics.tau=0.05",
                              "numerics.iteration_tol=1e-5", "numerics.max_iterations=300",
                              "numerics.preconditioner=\"multigrid\"", "numerics.mg_relinearize=" + every});
    auto cells = test::discs(p, {{8.0, 8.0, 3.0}});
    cells[0].theta = 0.3;
    solver::Simulation sim(p, cells);
    const double m0 = test::patch_sum(sim.cells()[0]);
    sim.advance_to(0.5);
    EXPECT_LT(std::abs(test::patch_sum(sim.cells()[0]) - m0) / std::abs(m0), 1e-10) << every;
    EXPECT_EQ(sim.step_stats().rejected, 0) << every;
    return std::make_pair(sim.cells()[0].com, double(sim.step_stats().iterations) / sim.step_stats().steps);
  };
  const auto [c0, it0] = run("0");
  const auto [c1, it1] = run("1");
  std::printf("iterations per step: operator once per try %.1f, every iteration %.1f\n", it0, it1);
  EXPECT_LT(std::hypot(c1[0] - c0[0], c1[1] - c0[1]), 1e-3);
  EXPECT_GT(std::hypot(c0[0] - 8.0, c0[1] - 8.0), 0.5);  // it moved
  EXPECT_LT(it1, 0.85 * it0);
}

TEST(Implicit, GivesUpEarlyATryThatWouldNotConvergeInTime) {
  // Two discs that overlap at the start, driven into each other: many tries
  // do not converge (measured: 88 of 243 tries with the default 40
  // iterations). With numerics.stall_exit a try whose measured contraction
  // cannot reach the tolerance within the limit is given up before it, and
  // retried with half the step, as at the limit (docs/numerics.md). Both runs
  // must land on t = 0.5 with each cell's integral kept; giving up early must
  // save at least a quarter of the iterations (measured: 2306 against 4709).
  // (From crossed interfaces the path depends on the step sequence, so the
  // two runs' states are not compared.)
  auto run = [](const std::string& on) {
    auto p = implicit_params({"init.n_cells=2", "init.radius=2.6", "physics.v0=2.4", "numerics.tau=0.05",
                              "run.t_end=0.5", "numerics.stall_exit=" + on});
    auto cells = test::discs(p, {{3.5, 6.0, 2.6}, {8.5, 6.0, 2.6}});
    cells[0].theta = 0.0;
    cells[1].theta = M_PI;
    solver::Simulation sim(p, cells);
    std::vector<double> m0;
    for (const auto& c : sim.cells()) m0.push_back(test::patch_sum(c));
    sim.advance_to(0.5);
    EXPECT_EQ(sim.time(), 0.5) << on;
    for (int i = 0; i < 2; ++i)
      EXPECT_LT(std::abs(test::patch_sum(sim.cells()[i]) - m0[i]) / std::abs(m0[i]), 1e-10) << on;
    const auto st = sim.step_stats();
    std::printf("stall_exit %s: %ld steps, %ld rejected, %ld unconverged, %ld iterations\n", on.c_str(), st.steps,
                st.rejected, st.unconverged, st.iterations);
    EXPECT_GT(st.unconverged, 10) << on;  // the case is one with failing tries
    EXPECT_LE(st.unconverged, st.rejected) << on;
    return st.iterations;
  };
  const long off = run("false"), on = run("true");
  EXPECT_LT(double(on), 0.75 * double(off));
}

TEST(Implicit, HoldingConvergedCellsFixedSkipsMapsAndKeepsTheAnswer) {
  // Six cells in a 48 x 12 box: a pair driven head-on and four cells moving
  // alone, whose iterations converge sooner than the pair's. With
  // numerics.freeze_tol a cell whose update is below that fraction of the
  // iteration tolerance is not mapped again until the others have converged;
  // then every cell is mapped once more and the try converges only if all
  // meet the tolerance (docs/numerics.md). Fixed steps of 0.02 (the same step
  // sequence for every run) to t = 0.6, against a reference solved to 1e-8.
  // The held run must skip maps (measured: 1343 maps in 1416 cell-iterations;
  // in so short a case the extra iteration of the last check eats the
  // saving, 1320 maps when every cell is mapped: the gain is measured on the
  // presets, docs/performance.md), keep every cell's integral to 1e-10 and
  // stay within 0.2 % of a radius of the reference (measured: 0.0013), as the
  // run that maps every cell does (0.0017).
  struct Out {
    std::vector<std::array<double, 2>> com;
    long maps, cell_iterations;
  };
  const int n = 6;
  auto run = [&](const std::string& freeze, const std::string& tol) {
    auto p = implicit_params({"domain.lx=48", "domain.ly=12", "numerics.patch_size=64", "init.n_cells=6",
                              "init.radius=2.6", "physics.v0=2.4", "random.D_r=0", "numerics.adaptive=false",
                              "numerics.tau=0.02", "numerics.max_iterations=200", "numerics.iteration_tol=" + tol,
                              "numerics.freeze_tol=" + freeze, "run.t_end=0.6"});
    auto cells = test::discs(
        p, {{4.0, 6.0, 2.6}, {9.6, 6.0, 2.6}, {18.0, 6.0, 2.4}, {26.0, 6.0, 2.4}, {34.0, 6.0, 2.4}, {42.0, 6.0, 2.4}});
    const double theta[n] = {0.0, M_PI, 0.5 * M_PI, 0.3, -0.5 * M_PI, 2.0};
    for (int i = 0; i < n; ++i) cells[i].theta = theta[i];
    solver::Simulation sim(p, cells);
    std::vector<double> m0;
    for (const auto& c : sim.cells()) m0.push_back(test::patch_sum(c));
    sim.advance_to(0.6);
    for (int i = 0; i < n; ++i)
      EXPECT_LT(std::abs(test::patch_sum(sim.cells()[i]) - m0[i]) / std::abs(m0[i]), 1e-10) << freeze;
    Out o;
    for (const auto& c : sim.cells()) o.com.push_back(c.com);
    o.maps = sim.step_stats().maps;
    o.cell_iterations = n * sim.step_stats().iterations;
    return o;
  };
  const Out ref = run("0", "1e-8"), all = run("0", "1e-3"), held = run("0.3", "1e-3");
  auto err = [&](const Out& o) {
    double e = 0;
    for (int i = 0; i < n; ++i)
      e = std::max(e, std::hypot(o.com[i][0] - ref.com[i][0], o.com[i][1] - ref.com[i][1]));
    return e;
  };
  std::printf("maps: every cell %ld of %ld, held %ld of %ld; centre error %.2g and %.2g\n", all.maps,
              all.cell_iterations, held.maps, held.cell_iterations, err(all), err(held));
  EXPECT_EQ(all.maps, all.cell_iterations);
  EXPECT_LT(double(held.maps), 0.97 * double(held.cell_iterations));
  EXPECT_LT(err(all), 0.002 * 2.6);
  EXPECT_LT(err(held), 0.002 * 2.6);
  EXPECT_GT(std::hypot(ref.com[0][0] - 4.0, ref.com[0][1] - 6.0), 0.3);  // the pair moved
}

TEST(Implicit, RefusesAnIterationToleranceAboveTheErrorBudget) {
  try {
    implicit_params({"numerics.error_tol=0.01", "numerics.iteration_tol=0.005"});
    auto p = implicit_params({"numerics.error_tol=0.01", "numerics.iteration_tol=0.005"});
    (void)solver::SimConfig::from(p);
    FAIL() << "accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("numerics.iteration_tol"), std::string::npos) << e.what();
  }
}

TEST(Implicit, MultigridRefusesAPatchItCannotCoarsen) {
  // 100 = 25 x 4 halves to 25 points, above the 16 the coarse solve allows.
  try {
    auto p = implicit_params({"numerics.preconditioner=\"multigrid\"", "numerics.patch_size=100", "domain.lx=20",
                              "domain.ly=20"});
    (void)solver::SimConfig::from(p);
    FAIL() << "accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("numerics.patch_size"), std::string::npos) << e.what();
  }
  auto p = implicit_params({"numerics.preconditioner=\"multigrid\"", "numerics.patch_size=96", "domain.lx=20",
                            "domain.ly=20"});
  EXPECT_NO_THROW((void)solver::SimConfig::from(p));
}

TEST(Implicit, SimConfigDefaultsAgreeWithTheDeclaredOnes) {
  // SimConfig's initialisers repeat the declared defaults; a default-constructed
  // one must agree with the one read from an empty configuration.
  const auto p = io::load_params(solver::solver_parameters(), "", {});
  const auto from = solver::SimConfig::from(p);
  const solver::SimConfig def;
  EXPECT_EQ(def.tau, from.tau);
  EXPECT_EQ(def.t_end, from.t_end);
  EXPECT_EQ(def.n_cells, from.n_cells);
  EXPECT_EQ(def.relax_time, from.relax_time);
  EXPECT_EQ(def.patch, from.patch);
  EXPECT_EQ(def.stab, from.stab);
  EXPECT_EQ(def.packing, from.packing);
  EXPECT_EQ(def.scheme, from.scheme);
  EXPECT_EQ(def.implicit.error_tol, from.implicit.error_tol);
  EXPECT_EQ(def.implicit.iteration_tol, from.implicit.iteration_tol);
  EXPECT_EQ(def.implicit.max_iterations, from.implicit.max_iterations);
  EXPECT_EQ(def.implicit.anderson_depth, from.implicit.anderson_depth);
  EXPECT_EQ(def.implicit.tau_start, from.implicit.tau_start);
  EXPECT_EQ(def.output_dt, from.output_dt);
  EXPECT_EQ(def.checkpoint_dt, from.checkpoint_dt);
}

TEST(Implicit, RandomNoiseIsAFunctionOfTimeNotOfTheSteps) {
  // The default noise (docs/models.md, "Random model: the noise"): theta(T) is
  // theta(0) plus the sum of the grid increments sqrt(2 D_r dt) N_k up to T,
  // whatever steps the solver took to get there.
  const double T = 0.5, dt = 0.01, dr = 1.0;
  const std::vector<std::vector<std::string>> runs = {
      {"numerics.scheme=\"implicit\""},
      {"numerics.scheme=\"implicit\"", "numerics.adaptive=false", "numerics.tau=0.004"},
      {"numerics.scheme=\"stabilized\"", "numerics.tau=0.001"}};
  std::vector<double> theta;
  long seed = 0;
  for (auto set : runs) {
    set.insert(set.end(), {"init.n_cells=1", "init.radius=2.6", "physics.v0=1", "random.D_r=1", "run.seed=7"});
    auto p = test::small_params(set);
    seed = p.integer("run.seed");
    auto cells = test::discs(p, {{6.0, 6.0, 2.6}});
    cells[0].theta = 0.0;
    solver::Simulation sim(p, cells);
    sim.advance_to(T);
    theta.push_back(sim.cells()[0].theta);
  }
  double expected = 0.0;
  for (int k = 0; k < int(std::lround(T / dt)); ++k)
    expected += std::sqrt(2 * dr * dt) * solver::normal(std::uint64_t(seed), 0, std::uint64_t(k));
  ASSERT_GT(std::abs(expected), 0.05);  // the path moved
  for (std::size_t r = 0; r < theta.size(); ++r) EXPECT_NEAR(theta[r], expected, 1e-12) << "run " << r;

  // The per-step option draws one increment per step: another step sequence, another path.
  std::vector<double> per_step;
  for (const char* tau : {"numerics.tau=0.004", "numerics.tau=0.002"}) {
    auto p = test::small_params({"numerics.scheme=\"implicit\"", "numerics.adaptive=false", tau, "init.n_cells=1",
                                 "init.radius=2.6", "physics.v0=1", "random.D_r=1", "run.seed=7",
                                 "random.noise=\"per-step\""});
    auto cells = test::discs(p, {{6.0, 6.0, 2.6}});
    cells[0].theta = 0.0;
    solver::Simulation sim(p, cells);
    sim.advance_to(T);
    per_step.push_back(sim.cells()[0].theta);
  }
  EXPECT_GT(std::abs(per_step[0] - per_step[1]), 1e-3);
}

TEST(Implicit, MapSpectrumFindsTheContactModeAndLeavesTheStateAsItWas) {
  // Two cells driven head-on, pressed together at t = 0.5. The slowest mode
  // of the map's iteration is a mode of the contact:
  // shared by the two cells, one gaining phi where the other loses it
  // (docs/numerics.md, "The spectrum of the map"). The diagnostic must undo
  // its tries: the state after it is the state before, bit for bit.
  auto p = implicit_params({"domain.lx=24", "domain.ly=12", "numerics.patch_size=80", "init.n_cells=2",
                            "init.radius=2.8", "physics.v0=2.4", "random.D_r=0", "run.t_end=1.5"});
  auto cells = test::discs(p, {{9.0, 6.0, 2.8}, {15.0, 6.0, 2.8}});
  cells[0].theta = 0.0;
  cells[1].theta = M_PI;
  solver::Simulation sim(p, cells);
  sim.advance_to(0.5);
  std::vector<solver::Field> before;
  for (const auto& c : sim.cells()) before.push_back(c.patch.phi);
  const double t = sim.time();
  const auto s = sim.map_spectrum(0.02, 30, 3);
  for (std::size_t i = 0; i < before.size(); ++i)
    EXPECT_TRUE((sim.cells()[i].patch.phi == before[i]).all()) << "cell " << i << " changed";
  EXPECT_EQ(sim.time(), t);
  EXPECT_LT(s.fixed_point_residual, 1e-9);
  ASSERT_GE(s.iterations_plain, 1);  // the plain iteration converges here, so
  ASSERT_FALSE(s.modes.empty());
  const auto& m = s.modes[0];
  std::printf("leading eigenvalue %.4f (+ %.1e i), residual %.1e; shares %.2f / %.2f, correlation %.2f, %d points\n",
              m.re, m.im, m.residual, m.cells[0].second, m.cells.size() > 1 ? m.cells[1].second : 0.0, m.correlation,
              m.extent);
  EXPECT_LT(std::hypot(m.re, m.im), 1.0);  // ... its spectral radius is below 1,
  EXPECT_GT(m.re, 0.5);                    // and slow: the step is large
  EXPECT_LT(m.residual, 1e-2);             // (a converged Ritz value)
  ASSERT_EQ(m.cells.size(), 2u);
  EXPECT_GT(m.cells[1].second, 0.3);  // both cells carry it
  EXPECT_LT(m.correlation, -0.2);     // and trade phi at the contact
  // The next step is the one it would have been without the diagnostic.
  solver::Simulation ref(p, cells);
  ref.advance_to(0.5);
  ref.step();
  sim.step();
  for (std::size_t i = 0; i < before.size(); ++i)
    EXPECT_TRUE((sim.cells()[i].patch.phi == ref.cells()[i].patch.phi).all()) << "cell " << i;
}

TEST(Implicit, ColoredSweepReachesTheSameFixedPointWhateverTheThreads) {
  // numerics.cell_sweep = "colored" maps touching cells in different colours,
  // each colour reading the new iterate of the colours before it
  // (docs/numerics.md, "Cells mapped colour by colour"). It changes the path of
  // the iteration, not its fixed point: three cells jammed in a row and one
  // alone, fixed steps of 0.02 to t = 0.4. Solved to 1e-8 the two sweeps agree
  // to 1e-6 of a radius (measured: 3e-9); at the default tolerance the colored
  // sweep stays within 0.2 % of a radius of that reference (measured: 7.5e-4
  // R, as the Jacobi sweep) and takes another path (another state; 149
  // iterations against 150);
  // each cell's integral is kept to 1e-10, and 1 and 2 threads give the same
  // state bit for bit.
  const int n = 4;
  struct Out {
    std::vector<std::array<double, 2>> com;
    std::vector<double> phi;
    long iterations;
  };
  auto run = [&](const std::string& sweep, const std::string& tol, int threads) {
    omp_set_num_threads(threads);
    auto p = implicit_params({"domain.lx=36", "domain.ly=12", "numerics.patch_size=64", "init.n_cells=4",
                              "init.radius=2.8", "physics.v0=2.4", "random.D_r=0", "numerics.adaptive=false",
                              "numerics.tau=0.02", "numerics.max_iterations=300", "numerics.iteration_tol=" + tol,
                              "numerics.cell_sweep=\"" + sweep + "\"", "run.t_end=0.4"});
    auto cells = test::discs(p, {{5.6, 6.0, 2.8}, {12.0, 6.0, 2.8}, {18.4, 6.0, 2.8}, {29.0, 6.0, 2.6}});
    const double theta[n] = {0.0, 0.5 * M_PI, M_PI, 0.7};
    for (int i = 0; i < n; ++i) cells[i].theta = theta[i];
    solver::Simulation sim(p, cells);
    std::vector<double> m0;
    for (const auto& c : sim.cells()) m0.push_back(test::patch_sum(c));
    sim.advance_to(0.4);
    omp_set_num_threads(2);
    Out o;
    for (int i = 0; i < n; ++i) {
      const auto& c = sim.cells()[i];
      EXPECT_LT(std::abs(test::patch_sum(c) - m0[i]) / std::abs(m0[i]), 1e-10) << sweep;
      o.com.push_back(c.com);
      o.phi.insert(o.phi.end(), c.patch.phi.data(), c.patch.phi.data() + c.patch.phi.size());
    }
    o.iterations = sim.step_stats().iterations;
    return o;
  };
  auto dist = [&](const Out& a, const Out& b) {
    double e = 0;
    for (int i = 0; i < n; ++i) e = std::max(e, std::hypot(a.com[i][0] - b.com[i][0], a.com[i][1] - b.com[i][1]));
    return e;
  };
  const Out ref = run("jacobi", "1e-8", 1), tight = run("colored", "1e-8", 1);
  const Out jac = run("jacobi", "1e-3", 1), col = run("colored", "1e-3", 1), col2 = run("colored", "1e-3", 2);
  std::printf(
      "colored against jacobi at 1e-8: %.2g; at 1e-3 against the reference: colored %.2g, jacobi %.2g; "
      "iterations %ld against %ld\n",
      dist(tight, ref), dist(col, ref), dist(jac, ref), col.iterations, jac.iterations);
  EXPECT_LT(dist(tight, ref), 1e-6 * 2.8);
  EXPECT_LT(dist(col, ref), 0.002 * 2.8);
  EXPECT_FALSE(col.phi == jac.phi) << "the colored sweep took the Jacobi sweep's path";
  EXPECT_TRUE(col.phi == col2.phi) << "the colored sweep differs between 1 and 2 threads";
  EXPECT_GT(std::hypot(ref.com[0][0] - 5.6, ref.com[0][1] - 6.0), 0.1);  // the row was pushed
}
