// The multigrid V-cycle of the implicit scheme's preconditioner
// (solver/src/multigrid.hpp, docs/numerics.md, "The multigrid
// preconditioner"): exact on Fourier modes when the stiffness is constant, a
// contraction on a cell's interface, and a fixed linear map.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <vector>

#include <functional>

#include "multigrid.hpp"
#include "spectral_solver.hpp"

using namespace cellfield::solver;

namespace {
constexpr double kH = 0.15, kKappa = 0.15 / 0.018;

// A cell's interface: a tanh disc of radius 2.8 in the middle of the patch and
// the double well's stiffness (3 phi^2 - 1)/(eps Ca), negative in the interface.
Field disc_stiffness(int L, Field* phi_out = nullptr) {
  Field a(L * L), phi(L * L);
  for (int b = 0; b < L; ++b)
    for (int x = 0; x < L; ++x) {
      const double r = std::hypot(x - L / 2.0, b - L / 2.0) * kH;
      const double p = std::tanh((2.8 - r) / (std::sqrt(2.0) * 0.15));
      phi[b * L + x] = p;
      a[b * L + x] = (3 * p * p - 1) / (0.15 * 0.018);
    }
  if (phi_out) *phi_out = phi;
  return a;
}

double norm2(const Field& f) { return std::sqrt(f.square().sum()); }
}  // namespace

TEST(Multigrid, CoarsestGridAndSupportedPatchSizes) {
  EXPECT_EQ(PatchMultigrid::coarsest(160), 5);
  EXPECT_EQ(PatchMultigrid::coarsest(128), 4);
  EXPECT_EQ(PatchMultigrid::coarsest(112), 7);
  EXPECT_EQ(PatchMultigrid::coarsest(100), 25);
  EXPECT_TRUE(PatchMultigrid::supports(96));
  EXPECT_FALSE(PatchMultigrid::supports(100));
}

TEST(Multigrid, IteratedCycleSolvesFourierModesExactlyForConstantStiffness) {
  // With a constant, cos(2 pi (n x + m y) / L) is an eigenfunction of
  // J = 1 - te Lap5 (a - kappa Lap5) with eigenvalue 1 + te K (a + kappa K),
  // K = (4 / h^2)(sin^2(pi n / L) + sin^2(pi m / L)): the solution of J d = r
  // for a sum of modes is known exactly.
  const int L = 64;
  const double te = 0.02;
  PatchMultigrid mg(L, kH, kKappa);
  for (double a0 : {0.0, 740.0}) {
    Field a = Field::Constant(L * L, a0), r = Field::Zero(L * L), exact = Field::Zero(L * L);
    for (auto [n, m] : {std::pair{1, 0}, {3, 2}, {9, 14}, {32, 31}}) {
      const double K = 4.0 / (kH * kH) * (std::pow(std::sin(M_PI * n / L), 2) + std::pow(std::sin(M_PI * m / L), 2));
      const double lambda = 1.0 + te * K * (a0 + kKappa * K);
      for (int b = 0; b < L; ++b)
        for (int x = 0; x < L; ++x) {
          const double c = std::cos(2 * M_PI * (n * x + m * b) / L);
          r[b * L + x] += c;
          exact[b * L + x] += c / lambda;
        }
    }
    PatchMultigrid::Operator op;
    PatchMultigrid::Workspace ws;
    mg.setup(a, te, op);
    Field d = Field::Zero(L * L), Jd, c;
    for (int k = 0; k < 40; ++k) {
      mg.apply(a, te, d, Jd);
      mg.vcycle(op, r - Jd, c, ws);
      d += c;
    }
    EXPECT_LT((d - exact).abs().maxCoeff(), 1e-10 * exact.abs().maxCoeff()) << "a = " << a0;
  }
}

TEST(Multigrid, CoarsestGridSolveIsExactForVariableStiffness) {
  // A 15-point patch is its own coarsest grid (15 is odd), so one V-cycle is
  // the direct solve of the reduced system alone. Against J d = r solved here
  // densely (J built column by column from apply), for a stiffness that varies
  // from point to point: equal to the single precision the cycle returns its
  // result in (relative 1e-5; measured 7e-8).
  const int L = 15, N = L * L;
  const double te = 0.02;
  PatchMultigrid mg(L, kH, kKappa);
  ASSERT_EQ(PatchMultigrid::coarsest(L), L);
  Field phi;
  const Field a = disc_stiffness(L, &phi);
  Eigen::MatrixXd J(N, N);
  for (int k = 0; k < N; ++k) {
    Field e = Field::Zero(N), Je;
    e[k] = 1;
    mg.apply(a, te, e, Je);
    J.col(k) = Je.matrix();
  }
  Field r(N);
  for (int k = 0; k < N; ++k) r[k] = std::sin(0.7 * k) + 0.3 * phi[k];
  const Field exact = J.partialPivLu().solve(r.matrix()).array();
  PatchMultigrid::Operator op;
  PatchMultigrid::Workspace ws;
  mg.setup(a, te, op);
  Field d;
  mg.vcycle(op, r, d, ws);
  EXPECT_LT((d - exact).abs().maxCoeff(), 1e-5 * exact.abs().maxCoeff());
}

// Right-preconditioned GMRES (no restart) on J d = r with M = one V-cycle: the
// iterations to a relative residual of tol. Anderson mixing of the map
// d -> d + M (r - J d) is a GMRES-like method, so these counts are what the
// preconditioner offers the implicit step.
using Preconditioner = std::function<void(const Field&, Field&)>;
int gmres_iterations(const PatchMultigrid& mg, const Field& a, double te, const Preconditioner& M, const Field& r,
                     double tol, int kmax) {
  const double beta = norm2(r);
  std::vector<Field> V{r / beta};
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kmax + 1, kmax);
  for (int j = 0; j < kmax; ++j) {
    Field z, w;
    M(V[j], z);
    mg.apply(a, te, z, w);
    for (int i = 0; i <= j; ++i) {
      H(i, j) = (w * V[i]).sum();
      w -= H(i, j) * V[i];
    }
    H(j + 1, j) = norm2(w);
    V.push_back(w / H(j + 1, j));
    Eigen::VectorXd e1 = Eigen::VectorXd::Zero(j + 2);
    e1[0] = beta;
    const Eigen::MatrixXd Hj = H.topLeftCorner(j + 2, j + 1);
    const Eigen::VectorXd y = Hj.colPivHouseholderQr().solve(e1);
    if ((Hj * y - e1).norm() <= tol * beta) return j + 1;
  }
  return kmax + 1;
}

TEST(Multigrid, PreconditionsACellsInterfaceBetterThanTheFftSolve) {
  // The linearised step of a disc whose interface has the double well's
  // negative stiffness, preconditioned by one V-cycle or by the implicit
  // scheme's constant-coefficient FFT solve (shift S = 1000, c = 2/(eps Ca)):
  // GMRES iterations to a residual of 1e-6. Measured: multigrid 14, 29, 36 (32
  // with the cycle in double precision) and
  // FFT 35, 102, 109 at te = 0.002, 0.02, 0.1.
  const int L = 64;
  Field phi;
  const Field a = disc_stiffness(L, &phi);
  PatchMultigrid mg(L, kH, kKappa);
  SpectralSolver fft(L, kH, 1);
  Field r(L * L);
  for (int k = 0; k < L * L; ++k) r[k] = std::sin(0.7 * k) * (1 - phi[k] * phi[k]);
  for (double te : {0.002, 0.02, 0.1}) {
    PatchMultigrid::Operator op;
    PatchMultigrid::Workspace ws;
    mg.setup(a, te, op);
    const int n_mg = gmres_iterations(mg, a, te, [&](const Field& x, Field& z) { mg.vcycle(op, x, z, ws); }, r, 1e-6,
                                      200);
    SpectralSolver::Coefficients co;
    co.a1 = te * (1000.0 + 2.0 / (0.15 * 0.018));
    co.a2 = te * kKappa;
    const int n_fft = gmres_iterations(
        mg, a, te,
        [&](const Field& x, Field& z) {
          std::copy(x.data(), x.data() + x.size(), fft.buffer(0));
          fft.solve_buffer(0, co, z);
        },
        r, 1e-6, 200);
    std::printf("te = %g: GMRES iterations to 1e-6: multigrid %d, FFT %d\n", te, n_mg, n_fft);
    EXPECT_LE(n_mg, 40) << "te = " << te;
    EXPECT_LT(2 * n_mg, n_fft) << "te = " << te;
  }
}

TEST(Multigrid, OneCycleIsALinearMap) {
  // Anderson mixing needs a fixed map: V(x + 2 y) = V(x) + 2 V(y) to the
  // rounding of the cycle's single precision (measured: 3.6e-7 of the largest
  // value; a cycle in double gave 1e-12).
  const int L = 32;
  const Field a = disc_stiffness(L);
  PatchMultigrid mg(L, kH, kKappa);
  PatchMultigrid::Operator op;
  PatchMultigrid::Workspace ws;
  mg.setup(a, 0.05, op);
  Field x(L * L), y(L * L), vx, vy, vs;
  for (int k = 0; k < L * L; ++k) x[k] = std::sin(0.3 * k), y[k] = std::cos(1.1 * k);
  mg.vcycle(op, x, vx, ws);
  mg.vcycle(op, y, vy, ws);
  mg.vcycle(op, x + 2 * y, vs, ws);
  EXPECT_LT((vs - vx - 2 * vy).abs().maxCoeff(), 2e-6 * vs.abs().maxCoeff());
}
