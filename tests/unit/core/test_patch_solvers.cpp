// The constant-coefficient FFT solves on a periodic patch (PatchSolver,
// SpectralSolver; both on the shared plans of solver/src/fft_plans.hpp): the
// solution satisfies the finite-difference system it stands for, applied in
// real space, and every thread's buffers give the same numbers, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <new>
#include <cmath>
#include <vector>

#include "cellfield/solver/patch_solver.hpp"
#include "fft_plans.hpp"
#include "spectral_solver.hpp"

using namespace cellfield::solver;

namespace {
constexpr double kH = 0.15;

// A patch of L x L points, row (y) major as the solver stores it.
struct Grid {
  int L;
  double at(const Field& f, int x, int y) const { return f[((y + L) % L) * L + (x + L) % L]; }
  Field minus_laplacian(const Field& f) const {  // -Lap5
    Field out(L * L);
    for (int y = 0; y < L; ++y)
      for (int x = 0; x < L; ++x)
        out[y * L + x] =
            (4 * at(f, x, y) - at(f, x + 1, y) - at(f, x - 1, y) - at(f, x, y + 1) - at(f, x, y - 1)) / (kH * kH);
    return out;
  }
  // (8 (f[+1] - f[-1]) - (f[+2] - f[-2])) / (12 h) along x (dx = 1) or y (dy = 1).
  Field central4(const Field& f, int dx, int dy) const {
    Field out(L * L);
    for (int y = 0; y < L; ++y)
      for (int x = 0; x < L; ++x)
        out[y * L + x] = (8 * (at(f, x + dx, y + dy) - at(f, x - dx, y - dy)) -
                          (at(f, x + 2 * dx, y + 2 * dy) - at(f, x - 2 * dx, y - 2 * dy))) /
                         (12 * kH);
    return out;
  }
};

Field rough_field(int L) {  // every wavenumber present
  Field f(L * L);
  for (int k = 0; k < L * L; ++k) f[k] = std::sin(0.37 * k * k + 0.11 * k) + 0.3 * std::cos(1.7 * k);
  return f;
}

double max_abs(const Field& f) { return f.abs().maxCoeff(); }
}  // namespace

TEST(PatchSolvers, SpectralSolveSatisfiesTheFiniteDifferenceSystem) {
  // (1 + a1 (-Lap5) + a2 Lap5^2 + ax D4x + ay D4y) u = rhs on a 48-point patch
  // (48 = 2^4 3, as the map's sizes), with and without the advection:
  // the residual is rounding (measured 2e-15 to 1e-14 of the right-hand side).
  const int L = 48;
  const Grid g{L};
  SpectralSolver s(L, kH, 1);
  const Field rhs = rough_field(L);
  for (const SpectralSolver::Coefficients c :
       {SpectralSolver::Coefficients{0.3, 0.0, 0.0, 0.0}, SpectralSolver::Coefficients{0.02, 0.004, 0.0, 0.0},
        SpectralSolver::Coefficients{0.02, 0.004, 0.7, -0.4}}) {
    Field u = rhs;
    s.solve(u, 0, c);
    const Field Ku = g.minus_laplacian(u);
    const Field residual =
        u + c.a1 * Ku + c.a2 * g.minus_laplacian(Ku) + c.ax * g.central4(u, 1, 0) + c.ay * g.central4(u, 0, 1) - rhs;
    EXPECT_LT(max_abs(residual), 1e-12 * max_abs(rhs)) << "a1 " << c.a1 << " a2 " << c.a2 << " ax " << c.ax;
    EXPECT_GT(max_abs(u - rhs), 1e-3 * max_abs(rhs));  // the solve did something
  }
}

TEST(PatchSolvers, PatchSolveSatisfiesTheFiniteDifferenceSystemAndTransformsAreUnnormalised) {
  // (1 + a1 (-Lap5) + a2 Lap5^2) u = rhs, the form of the stabilized step and
  // of the model fields' diffusion; the bare transform pair returns L^2 times
  // its input.
  const int L = 40;
  const Grid g{L};
  const auto s = PatchSolver::linear_operator(L, kH, 0.05, 0.001, 1);
  const Field rhs = rough_field(L);
  Field u = rhs;
  s->solve(u, 0);
  const Field Ku = g.minus_laplacian(u);
  const Field residual = u + 0.05 * Ku + 0.001 * g.minus_laplacian(Ku) - rhs;
  EXPECT_LT(max_abs(residual), 1e-12 * max_abs(rhs));
  Field t = rhs;
  s->transforms_only(t, 0);
  EXPECT_LT(max_abs(t / double(L * L) - rhs), 1e-13 * L * L);
}

TEST(PatchSolvers, EveryThreadsBuffersGiveTheSameNumbers) {
  // The solvers keep one buffer pair per thread; a solve on thread 1's buffers
  // is thread 0's, bit for bit (the same plan executed on other memory).
  const int L = 64;
  const Field rhs = rough_field(L);
  SpectralSolver s(L, kH, 2);
  const SpectralSolver::Coefficients c{0.01, 0.002, 0.3, 0.2};
  Field u0, u1;
  std::copy(rhs.data(), rhs.data() + rhs.size(), s.buffer(0));
  s.solve_buffer(0, c, u0);
  std::copy(rhs.data(), rhs.data() + rhs.size(), s.buffer(1));
  s.solve_buffer(1, c, u1);
  ASSERT_NE(s.buffer(0), s.buffer(1));
  EXPECT_TRUE(std::equal(u0.data(), u0.data() + u0.size(), u1.data()));
  const auto p = PatchSolver::linear_operator(L, kH, 0.01, 0.002, 2);
  Field v0 = rhs, v1 = rhs;
  p->solve(v0, 0);
  p->solve(v1, 1);
  ASSERT_NE(p->buffer(0), p->buffer(1));
  EXPECT_TRUE(std::equal(v0.data(), v0.data() + v0.size(), v1.data()));
}

#if !defined(__SANITIZE_ADDRESS__)  // (AddressSanitizer reports an allocation this size itself)
TEST(PatchSolvers, APatchTooLargeForMemoryThrowsBadAlloc) {
  // 2^20 x 2^20 points: 8 TiB per buffer, more than any machine here has; the
  // constructor frees what it got and throws (the app's "out of memory" error)
  // instead of planning on a null buffer.
  EXPECT_THROW(FftPlans(1 << 20, 2), std::bad_alloc);
}
#endif
