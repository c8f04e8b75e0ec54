// The pieces of a distributed run that need no second process: the split of
// the box, the fixed-point sum fields and the exact sums (docs/parallel.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <cstring>
#include <cmath>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/comm.hpp"
#include "cellfield/solver/decomposition.hpp"
#include "cellfield/solver/sum_fields.hpp"

using namespace cellfield;
using solver::Decomposition;

namespace {
io::Grid grid(int nx, int ny) {
  io::Grid g;
  g.nx = nx;
  g.ny = ny;
  g.h = 0.15;
  g.periodic = true;
  return g;
}
}  // namespace

TEST(Decomposition, BlocksTileTheGridAndEveryPointHasOneOwner) {
  const auto g = grid(301, 203);
  const Decomposition d(g, 64, 6);  // halo 34
  ASSERT_EQ(d.px() * d.py(), 6);
  EXPECT_EQ(d.halo(), 34);
  std::vector<int> hits(std::size_t(g.nx) * g.ny, 0);
  for (int r = 0; r < 6; ++r) {
    const auto b = d.block(r);
    EXPECT_GE(b[1] - b[0], d.halo());
    EXPECT_GE(b[3] - b[2], d.halo());
    for (int y = b[2]; y < b[3]; ++y)
      for (int x = b[0]; x < b[1]; ++x) {
        ++hits[std::size_t(y) * g.nx + x];
        // The owner of a centre at the point (and at its periodic images).
        EXPECT_EQ(d.owner((x + 0.5) * g.h, (y + 0.5) * g.h), r);
        EXPECT_EQ(d.owner((x + 0.5 - g.nx) * g.h, (y + 0.5 + 2 * g.ny) * g.h), r);
      }
    const auto w = d.window(r);
    EXPECT_LE(w.w, g.nx);
    EXPECT_LE(w.h, g.ny);
  }
  EXPECT_TRUE(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));
}

TEST(Decomposition, PicksTheSplitWithTheSmallestHalosAndNamesTheLargestUsableCount) {
  // A long box: 4 processes split it along its length only.
  const Decomposition d(grid(400, 100), 64, 4);
  EXPECT_EQ(d.px(), 4);
  EXPECT_EQ(d.py(), 1);
  EXPECT_EQ(d.window(0).h, 100);  // not split along y: the whole extent, no halo
  EXPECT_EQ(d.window(0).w, 100 + 2 * 34);
  // Neighbours on the periodic ring.
  EXPECT_EQ(d.neighbours(0)[0], 3);
  EXPECT_EQ(d.neighbours(3)[1], 0);
  EXPECT_EQ(d.adjacent(0), (std::vector<int>{1, 3}));
  // 12 blocks of 33 points are thinner than a halo of 34.
  try {
    Decomposition(grid(400, 100), 64, 12);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::usage);
    EXPECT_NE(std::string(e.what()).find("use at most 11 processes"), std::string::npos) << e.what();
  }
}

TEST(SumFields, FixedPointSumsDoNotDependOnTheOrderOfTheCells) {
  // Forty random patches: assembled in two orders, the integers are identical,
  // and "sum minus own" is exactly zero where a cell is alone.
  const auto g = grid(50, 40);
  const int L = 16, n = 40;
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pos(-30, 80);
  std::vector<io::PatchPlacement> pl(n);
  std::vector<std::vector<double>> v(n, std::vector<double>(L * L));
  for (int i = 0; i < n; ++i) {
    pl[i] = {pos(gen), pos(gen), L, L};
    for (auto& x : v[i]) x = u(gen) * std::pow(10.0, u(gen) * 3);
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto assemble = [&](const std::vector<int>& ord) {
    solver::SumFields s(g, 1);
    std::vector<io::PatchPlacement> p;
    std::vector<std::vector<const double*>> c(1);
    for (int i : ord) p.push_back(pl[i]), c[0].push_back(v[i].data());
    s.assemble(p, c);
    return s;
  };
  const auto a = assemble(order);
  std::shuffle(order.begin(), order.end(), gen);
  auto b = assemble(order);
  EXPECT_EQ(a.window().w, 50);
  EXPECT_EQ(b.raw(0), const_cast<solver::SumFields&>(a).raw(0));
  // A single cell: sum minus own is 0 everywhere, exactly.
  solver::SumFields one(g, 1);
  one.assemble({pl[0]}, {{v[0].data()}});
  std::vector<double> out(L * L);
  one.gather_minus(0, pl[0], v[0].data(), out.data());
  EXPECT_TRUE(std::all_of(out.begin(), out.end(), [](double x) { return x == 0.0; }));
  // And the sum itself is the value to within half a unit of 2^-36.
  one.gather(0, pl[0], out.data());
  for (int k = 0; k < L * L; ++k) EXPECT_NEAR(out[k], v[0][k], std::ldexp(1.0, -37) * 1.0001);
  // A value beyond the fixed point's range poisons the fields: every value read is NaN.
  v[1][7] = 2e6;
  solver::SumFields bad(g, 1);
  bad.assemble({pl[0], pl[1]}, {{v[0].data(), v[1].data()}});
  EXPECT_TRUE(bad.poisoned());
  bad.gather(0, pl[0], out.data());
  EXPECT_TRUE(std::isnan(out[0]));
}

TEST(SumFields, TheVectorisedFixedPointConversionIsLlrintBelowItsBound) {
  // to_fixed_small (the sum fields' fast path) must round exactly as llrint
  // (to_fixed) for every |v| < kSmall: uniform values over the whole range and
  // near 0, both signs, and exact ties (k + 1/2) 2^-36, which must go to the
  // even neighbour.
  using solver::to_fixed, solver::to_fixed_small;
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> wide(-solver::kSmall, solver::kSmall), narrow(-2.0, 2.0);
  const double q = std::ldexp(1.0, -solver::SumFields::kFractionBits);
  long checked = 0;
  for (int k = 0; k < 200000; ++k) {
    for (double v : {wide(gen), narrow(gen), narrow(gen) * 1e-9}) {
      ASSERT_EQ(to_fixed_small(v), to_fixed(v)) << v;
      ++checked;
    }
    const double tie = (double(std::int64_t(gen() % (1u << 30)) - (1 << 29)) + 0.5) * q;
    ASSERT_EQ(to_fixed_small(tie), to_fixed(tie)) << tie;
    ASSERT_EQ(to_fixed_small(tie) % 2, 0) << tie;  // ties to even
  }
  for (double v : {0.0, -0.0, q / 2, -q / 2, 1.5 * q, -1.5 * q, std::nextafter(solver::kSmall, 0.0),
                   -std::nextafter(solver::kSmall, 0.0)})
    EXPECT_EQ(to_fixed_small(v), to_fixed(v)) << v;
  EXPECT_EQ(checked, 600000);
  const double row[3] = {0.5, -1.0, solver::kSmall};
  EXPECT_TRUE(solver::all_small(row, 2));
  EXPECT_FALSE(solver::all_small(row, 3));
  const double nan_row[2] = {0.0, std::nan("")};
  EXPECT_FALSE(solver::all_small(nan_row, 2));  // a NaN takes the checked path, which flags it
}

TEST(ExactSums, SameBitsForAnyOrderAndCloseToTheTrueSum) {
  std::mt19937_64 gen(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 1000, k = 3;
  std::vector<double> v(n * k);
  for (int i = 0; i < n; ++i) {
    v[i * k] = u(gen);                                   // O(1)
    v[i * k + 1] = u(gen) * 1e-8;                        // tiny
    v[i * k + 2] = u(gen) * std::pow(10.0, 6 * u(gen));  // mixed magnitudes
  }
  const auto& comm = *solver::serial_comm();
  const auto s1 = solver::exact_sums(comm, v.data(), n, k, n);
  // The cells in another order.
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), gen);
  std::vector<double> w(n * k);
  for (int i = 0; i < n; ++i)
    for (int e = 0; e < k; ++e) w[i * k + e] = v[perm[i] * k + e];
  const auto s2 = solver::exact_sums(comm, w.data(), n, k, n);
  for (int e = 0; e < k; ++e) {
    EXPECT_EQ(std::memcmp(&s1[e], &s2[e], sizeof(double)), 0) << e;
    long double ref = 0, mx = 0;
    for (int i = 0; i < n; ++i) ref += v[i * k + e], mx = std::max<long double>(mx, std::abs(v[i * k + e]));
    // Each value rounded to 2^-(62 - 10) of the largest magnitude's power of two.
    EXPECT_LE(std::abs(double(s1[e] - ref)), double(mx) * n * std::ldexp(1.0, -51)) << e;
  }
  v[5] = std::nan("");
  EXPECT_TRUE(std::isnan(solver::exact_sums(comm, v.data(), n, k, n)[2]));
}
