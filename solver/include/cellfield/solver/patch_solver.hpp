#pragma once
// The semi-implicit step on one L x L patch, solved with FFTW (docs/numerics.md):
//
//   (1 + tau (S + c) K + tau kappa K^2) phi^{n+1} = phi* + tau Lap(N(phi*) - S phi*)
//
// K is the symbol of -Lap for the 5-point Laplacian, so the scheme is a finite-
// difference scheme solved exactly in Fourier space. Plans are created once;
// each thread executes them on its own buffers.
#include <memory>
#include <vector>

#include "cellfield/solver/cell_patch.hpp"

namespace cellfield::solver {

class FftPlans;

class PatchSolver {
 public:
  // stab: S; linear: c of the implicit c * phi part of mu; kappa: of -kappa Lap phi.
  PatchSolver(int L, double h, double tau, double stab, double linear, double kappa, int n_threads);
  // Solves (1 + a1 K + a2 K^2) u = rhs, K the symbol of -Lap5: e.g. a1 = tau D,
  // a2 = 0 for an implicit diffusion step of a model field (P, Q).
  static std::unique_ptr<PatchSolver> linear_operator(int L, double h, double a1, double a2, int n_threads);
  ~PatchSolver();
  PatchSolver(const PatchSolver&) = delete;
  PatchSolver& operator=(const PatchSolver&) = delete;

  // Replaces `rhs` by the solution of the implicit system (thread `t`'s buffers).
  void solve(Field& rhs, int t) const;
  // Thread t's real input buffer (L*L, FFTW-aligned): fill it, then call
  // solve_buffer(t, out) to get the solution in `out` (saves one copy).
  double* buffer(int t) const;
  void solve_buffer(int t, Field& out) const;
  // Forward and backward transforms only (for the benchmark's FFT-only figure).
  void transforms_only(Field& data, int t) const;
  int size() const { return L_; }

 private:
  PatchSolver(int L, double h, double a1, double a2, int n_threads, bool);
  int L_;
  std::vector<double> denom_;  // 1 / ((1 + tau (S + c) K + tau kappa K^2) L^2), half spectrum
  std::unique_ptr<FftPlans> fft_;
};

}  // namespace cellfield::solver
