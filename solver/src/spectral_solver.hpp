#pragma once
// Constant-coefficient solves on an L x L periodic patch by FFT, with the
// coefficients given per call (docs/numerics.md, "The implicit step"):
//
//   (1 + a1 K + a2 K^2 + i (ax sx + ay sy)) u = rhs
//
// K is the symbol of -Lap5 (5-point Laplacian) and i sx, i sy those of the
// fourth-order central first differences d/dx, d/dy, so ax d/dx + ay d/dy is a
// uniform advection inside the solve. Unlike PatchSolver the denominators are
// not fixed at construction: the implicit scheme changes its effective step
// from one step to the next. Plans are made once (FFTW_ESTIMATE: the same
// rounding on every run); each thread uses its own buffers (fft_plans.hpp).
#include <vector>

#include "cellfield/solver/cell_patch.hpp"
#include "fft_plans.hpp"

namespace cellfield::solver {

class SpectralSolver {
 public:
  SpectralSolver(int L, double h, int n_threads);

  struct Coefficients {
    double a1 = 0, a2 = 0, ax = 0, ay = 0;
  };
  // Thread t's real input buffer (L*L, FFTW-aligned): fill it with the
  // right-hand side, then solve_buffer(t, c, out) leaves the solution in out.
  double* buffer(int t) const { return fft_.real(t); }
  void solve_buffer(int t, const Coefficients& c, Field& out) const;
  // Solves in place.
  void solve(Field& rhs, int t, const Coefficients& c) const;
  int size() const { return L_; }

 private:
  int L_;
  std::vector<double> K_;        // symbol of -Lap5, half spectrum, row m (y) major
  std::vector<double> sx_, sy_;  // symbols of the central differences (imaginary parts)
  FftPlans fft_;                 // not copyable, so neither is the solver
};

}  // namespace cellfield::solver
