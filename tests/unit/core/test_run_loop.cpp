// The run loop's own pieces: the passive relaxation run step by step (for its
// progress lines) is the same relaxation bit for bit, and the memory estimate
// counts what the cells hold (the agreement with the measured peak memory of a
// run is tested end to end in
// Errors.MemoryEstimateMatchesPeakAndRefusesTooLargeRuns).
#include <gtest/gtest.h>

#include <cstring>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/memory_estimate.hpp"
#include "sim_helpers.hpp"

using namespace cellfield;

TEST(Run, RelaxationInStepsIsBitwiseTheSame) {
  const auto p = test::small_params({"domain.lx=24", "domain.ly=24", "init.n_cells=12", "init.packing=0.8"});
  solver::Simulation whole(p), steps(p);
  const double tau = whole.config().tau;
  whole.relax(40 * tau);
  for (int k = 0; k < 40; ++k) steps.relax(tau);
  ASSERT_EQ(whole.n_cells(), steps.n_cells());
  for (int i = 0; i < whole.n_cells(); ++i) {
    const auto& a = whole.cells()[i].patch;
    const auto& b = steps.cells()[i].patch;
    EXPECT_EQ(a.placement().ox, b.placement().ox);
    EXPECT_EQ(a.placement().oy, b.placement().oy);
    ASSERT_EQ(a.phi.size(), b.phi.size());
    EXPECT_EQ(std::memcmp(a.phi.data(), b.phi.data(), sizeof(double) * a.phi.size()), 0) << "cell " << i;
  }
}

TEST(MemoryEstimate, CountsThePerCellArraysOfEachModelAndScheme) {
  const auto bytes = [](std::vector<std::string> set) {
    const auto p = test::small_params(std::move(set));
    return solver::estimate_memory(p, solver::SimConfig::from(p), 1);
  };
  const double L2 = 64.0 * 64.0;
  // Random model, stabilized scheme: kPerCellArrays doubles per point and cell.
  const auto r = bytes({"init.n_cells=4"});
  EXPECT_DOUBLE_EQ(r.per_cell_bytes, 4 * L2 * 8 * solver::kPerCellArrays);
  EXPECT_DOUBLE_EQ(r.grid_bytes,
                   80.0 * 80.0 * 8 * 2);  // 12 / 0.15 = 80 points a side, w and B sums
  // Twice the cells, twice the per-cell part; the grid part stays.
  const auto r8 = bytes({"init.n_cells=8"});
  EXPECT_DOUBLE_EQ(r8.per_cell_bytes, 2 * r.per_cell_bytes);
  EXPECT_DOUBLE_EQ(r8.grid_bytes, r.grid_bytes);
  // Polar: two fields (Px, Py) and a varying velocity (vx, vy) per cell.
  const auto pol = bytes({"init.n_cells=4", "model.name=polar"});
  EXPECT_GE(pol.per_cell_bytes, 4 * L2 * 8 * (solver::kPerCellArrays + 4));
  // Linearized scheme: w'' on top.
  const auto lin = bytes({"init.n_cells=4", "numerics.scheme=linearized"});
  EXPECT_DOUBLE_EQ(lin.per_cell_bytes, 4 * L2 * 8 * (solver::kPerCellArrays + 1));
}

TEST(MemoryEstimate, SizesParseAndPrint) {
  EXPECT_DOUBLE_EQ(solver::parse_memory_size("8G", "--max-memory"), 8.0 * (1 << 30));
  EXPECT_DOUBLE_EQ(solver::parse_memory_size("512MiB", "--max-memory"), 512.0 * (1 << 20));
  EXPECT_DOUBLE_EQ(solver::parse_memory_size("2.5g", "--max-memory"), 2.5 * (1 << 30));
  EXPECT_DOUBLE_EQ(solver::parse_memory_size("1e9", "--max-memory"), 1e9);
  for (const char* bad : {"", "G", "-1G", "8X", "nan", "0"})
    EXPECT_THROW(solver::parse_memory_size(bad, "--max-memory"), Error) << bad;
  EXPECT_EQ(solver::format_bytes(1536.0 * (1 << 20)), "1.5 GiB");
  EXPECT_EQ(solver::format_bytes(320.0 * (1 << 20)), "320 MiB");
  EXPECT_EQ(solver::format_bytes(100), "100 B");
}
