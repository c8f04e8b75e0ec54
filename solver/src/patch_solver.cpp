#include "cellfield/solver/patch_solver.hpp"

#include <algorithm>
#include <cmath>

#include "fft_plans.hpp"

namespace cellfield::solver {

PatchSolver::PatchSolver(int L, double h, double tau, double stab, double linear, double kappa, int n_threads)
    : PatchSolver(L, h, tau * (stab + linear), tau * kappa, n_threads, true) {}

std::unique_ptr<PatchSolver> PatchSolver::linear_operator(int L, double h, double a1, double a2, int n_threads) {
  return std::unique_ptr<PatchSolver>(new PatchSolver(L, h, a1, a2, n_threads, true));
}

PatchSolver::PatchSolver(int L, double h, double a1, double a2, int n_threads, bool) : L_(L) {
  const int Lh = L / 2 + 1;
  denom_.resize(std::size_t(L) * Lh);
  for (int m = 0; m < L; ++m) {
    const double sy = std::sin(M_PI * m / L);
    for (int n = 0; n < Lh; ++n) {
      const double sx = std::sin(M_PI * n / L);
      const double K = 4.0 / (h * h) * (sx * sx + sy * sy);  // symbol of -Laplacian (5-point)
      denom_[std::size_t(m) * Lh + n] = 1.0 / ((1.0 + a1 * K + a2 * K * K) * double(L) * L);
    }
  }
  fft_ = std::make_unique<FftPlans>(L, n_threads);
}

PatchSolver::~PatchSolver() = default;

double* PatchSolver::buffer(int t) const { return fft_->real(t); }

void PatchSolver::solve(Field& rhs, int t) const {
  std::copy(rhs.data(), rhs.data() + fft_->points(), fft_->real(t));
  solve_buffer(t, rhs);
}

void PatchSolver::solve_buffer(int t, Field& out) const {
  const std::size_t n = fft_->points(), nh = fft_->modes();
  fftw_complex* spec = fft_->spectrum(t);
  fft_->forward(t);
  for (std::size_t k = 0; k < nh; ++k) {
    spec[k][0] *= denom_[k];
    spec[k][1] *= denom_[k];
  }
  fft_->backward(t);
  out.resize(n);
  std::copy(fft_->real(t), fft_->real(t) + n, out.data());
}

void PatchSolver::transforms_only(Field& data, int t) const {
  const std::size_t n = fft_->points();
  std::copy(data.data(), data.data() + n, fft_->real(t));
  fft_->forward(t);
  fft_->backward(t);
  std::copy(fft_->real(t), fft_->real(t) + n, data.data());
}

}  // namespace cellfield::solver
