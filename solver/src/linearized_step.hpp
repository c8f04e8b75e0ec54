#pragma once
// The linearised implicit relaxation step (numerics.scheme = "linearized"):
//
//   (I + tau kappa Lap^2 - tau Lap A) delta = tau Lap mu(phi*),   phi^{n+1} = phi* + delta
//
// with A(x) >= 0 the convex part of the local linearisation of the explicit
// chemical potential (double well and interaction, the other cells held
// fixed). The variable-coefficient system is solved matrix-free with Eigen's
// BiCGSTAB, preconditioned by the constant-coefficient operator
// (A -> 2/(eps Ca), its bulk value) inverted with FFTW.
#include <Eigen/Core>

#include "cellfield/solver/cell_patch.hpp"
#include "cellfield/solver/patch_solver.hpp"

namespace cellfield::solver {

struct LinearizedStats {
  int iterations = 0;
  double error = 0.0;
};

// Solves for delta in place of `rhs` (size L*L). `A` is the coefficient field,
// `pre` the FFT preconditioner, `t` the thread index for its buffers.
LinearizedStats solve_linearized(int L, double h, double tau, double kappa, const Field& A, const PatchSolver& pre,
                                 int t, double tol, int max_iter, Field& rhs);

}  // namespace cellfield::solver
