// Resuming with another numerics.patch_size: Simulation::restore re-embeds
// every per-cell patch array of the checkpoint, centred, padded with its own
// far-field value (docs/file-format.md, "Resuming with another patch size").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cellfield/io/error.hpp"
#include "sim_helpers.hpp"

using namespace cellfield;

namespace {
// Implicit scheme (phi_prev, phi_prev2 in the checkpoint), polar model (two
// fields and their history), 4 active cells.
std::vector<std::string> base(int L) {
  return {"domain.lx=16",
          "domain.ly=16",
          "init.n_cells=4",
          "init.packing=0.5",
          "numerics.scheme=\"implicit\"",
          "model.name=\"polar\"",
          "physics.v0=1.0",
          "numerics.patch_size=" + std::to_string(L)};
}
// Sum over a cell's patch of (v - far) h^2 for each of the n cells.
std::vector<double> integrals(const std::vector<double>& v, int n, int L, double h) {
  std::vector<double> out(n);
  for (int i = 0; i < n; ++i) {
    const double* p = v.data() + std::size_t(i) * L * L;
    const double far = io::far_field_value(p, L);
    double s = 0;
    for (int j = 0; j < L * L; ++j) s += p[j] - far;
    out[i] = s * h * h;
  }
  return out;
}
}  // namespace

TEST(ResumePatch, LargerPatchKeepsEveryCellsIntegralAndContinues) {
  const int L0 = 56, L1 = 72;
  solver::Simulation a(test::small_params(base(L0)));
  a.advance_to(0.05);
  const io::Checkpoint cp = a.checkpoint(0);
  ASSERT_TRUE(cp.reals.count("phi_prev2")) << "the implicit history should be in the checkpoint";
  ASSERT_TRUE(cp.reals.count("field_prev_Px"));

  solver::Simulation b(test::small_params(base(L1)));
  b.restore(cp);
  const io::Checkpoint cq = b.checkpoint(0);
  const int n = a.n_cells();
  const double h = a.config().grid.h;
  for (const char* key : {"phi", "phi_prev", "phi_prev2", "field_Px", "field_Py", "field_prev_Px"}) {
    ASSERT_EQ(cq.reals.at(key).size(), std::size_t(n) * L1 * L1) << key;
    const auto before = integrals(cp.reals.at(key), n, L0, h), after = integrals(cq.reals.at(key), n, L1, h);
    for (int i = 0; i < n; ++i) {
      const double scale = std::max(std::abs(before[i]), 1e-300);
      EXPECT_LE(std::abs(after[i] - before[i]), 1e-12 * scale) << key << " cell " << i;
    }
  }
  // The history's integrals keep their difference from phi's (each array is
  // padded with its own far field, and the history then shifted; without the
  // shift the second-order step would change the cell's integral after the
  // resume, docs/file-format.md).
  auto sums = [&](const io::Checkpoint& c, const char* key, int L) {
    std::vector<double> out(n, 0.0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < L * L; ++j) out[i] += c.reals.at(key)[std::size_t(i) * L * L + j];
    return out;
  };
  for (const char* key : {"phi_prev", "phi_prev2"}) {
    const auto p0 = sums(cp, "phi", L0), h0 = sums(cp, key, L0), p1 = sums(cq, "phi", L1), h1 = sums(cq, key, L1);
    for (int i = 0; i < n; ++i)
      EXPECT_LE(std::abs((h1[i] - p1[i]) - (h0[i] - p0[i])), 1e-12 * std::abs(p1[i])) << key << " cell " << i;
  }
  // phi integrates to about twice the cell's area (phi - far = 2 inside).
  for (int i = 0; i < n; ++i) EXPECT_GT(integrals(cp.reals.at("phi"), n, L0, h)[i], 1.0);
  // Offsets move by half the growth, the values sit at the same grid points.
  for (int i = 0; i < 2 * n; ++i) EXPECT_EQ(cq.ints.at("offset")[i], cp.ints.at("offset")[i] - (L1 - L0) / 2);
  const auto& p0 = cp.reals.at("phi");
  const auto& p1 = cq.reals.at("phi");
  for (int i = 0; i < n; ++i)
    for (int b2 = 0; b2 < L0; ++b2)
      for (int a2 = 0; a2 < L0; ++a2)
        ASSERT_EQ(p1[std::size_t(i) * L1 * L1 + std::size_t(b2 + 8) * L1 + a2 + 8],
                  p0[std::size_t(i) * L0 * L0 + std::size_t(b2) * L0 + a2]);
  EXPECT_EQ(cq.step, cp.step);
  EXPECT_EQ(cq.time, cp.time);
  EXPECT_EQ(cq.reals.at("implicit_control"), cp.reals.at("implicit_control"));

  // Both continue; the cells' centres agree to a small fraction of a grid
  // spacing: the patches differ only in far field, but 56 points hold these
  // cells with phi = -0.96 at the edge, and the adaptive steps differ
  // (measured: at most 0.022 h after 0.1 time units, in which the cells move
  // about 0.1 = 0.7 h; a wrong re-embedding moves a cell by 8 h).
  a.advance_to(0.15);
  b.advance_to(0.15);
  double worst = 0;
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 2; ++d) {
      EXPECT_NEAR(b.cells()[i].com[d], a.cells()[i].com[d], 0.05 * h) << "cell " << i;
      worst = std::max(worst, std::abs(b.cells()[i].com[d] - a.cells()[i].com[d]) / h);
    }
  std::printf("largest centre difference after the resume with the larger patch: %.3g h\n", worst);
}

TEST(ResumePatch, SmallerPatchRefusedUnlessEveryCellFits) {
  solver::Simulation a(test::small_params(base(64)));
  a.advance_to(0.02);
  const io::Checkpoint cp = a.checkpoint(0);
  // 4 cells at packing 0.5 in 16 x 16 have radius about 3.2 (about 50
  // points across at h = 0.15 with the interface): 26 points cannot hold them
  // (the configuration check passes for the discs of radius 1 given here).
  solver::Simulation tiny(test::small_params({"domain.lx=16", "domain.ly=16", "init.n_cells=4", "init.radius=1.0",
                                              "numerics.scheme=\"implicit\"", "model.name=\"polar\"", "physics.v0=1.0",
                                              "numerics.patch_size=26"}));
  try {
    tiny.restore(cp);
    FAIL() << "a patch too small for the cells was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("numerics.patch_size = 26 is smaller than the checkpoint's 64"), std::string::npos) << m;
    EXPECT_NE(m.find("use numerics.patch_size >="), std::string::npos) << m;
    EXPECT_EQ(e.code(), ExitCode::usage);
  }
  // A smaller patch that holds every cell is accepted: the kept centre is the old one.
  solver::Simulation mid(test::small_params(base(58)));
  ASSERT_NO_THROW(mid.restore(cp));
  const auto cq = mid.checkpoint(0);
  const auto& p0 = cp.reals.at("phi");
  const auto& p1 = cq.reals.at("phi");
  for (int b2 = 0; b2 < 58; ++b2)
    for (int a2 = 0; a2 < 58; ++a2) ASSERT_EQ(p1[std::size_t(b2) * 58 + a2], p0[std::size_t(b2 + 3) * 64 + a2 + 3]);
}
