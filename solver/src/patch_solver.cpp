#include "cellfield/solver/patch_solver.hpp"

#include <cmath>
#include <mutex>

namespace cellfield::solver {

namespace {
std::mutex& planner_mutex() {  // FFTW's planner is not thread-safe
  static std::mutex m;
  return m;
}
}  // namespace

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
  buf_.resize(std::max(1, n_threads));
  for (auto& b : buf_) {
    b.real = fftw_alloc_real(std::size_t(L) * L);
    b.spec = fftw_alloc_complex(std::size_t(L) * Lh);
  }
  std::lock_guard<std::mutex> lock(planner_mutex());
  // FFTW_ESTIMATE: the same plan (hence the same rounding) on every run.
  fwd_ = fftw_plan_dft_r2c_2d(L, L, buf_[0].real, buf_[0].spec, FFTW_ESTIMATE);
  bwd_ = fftw_plan_dft_c2r_2d(L, L, buf_[0].spec, buf_[0].real, FFTW_ESTIMATE);
}

PatchSolver::~PatchSolver() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  fftw_destroy_plan(fwd_);
  fftw_destroy_plan(bwd_);
  for (auto& b : buf_) {
    fftw_free(b.real);
    fftw_free(b.spec);
  }
}

void PatchSolver::solve(Field& rhs, int t) const {
  const auto& b = buf_[t];
  const std::size_t n = std::size_t(L_) * L_, nh = std::size_t(L_) * (L_ / 2 + 1);
  std::copy(rhs.data(), rhs.data() + n, b.real);
  fftw_execute_dft_r2c(fwd_, b.real, b.spec);
  for (std::size_t k = 0; k < nh; ++k) {
    b.spec[k][0] *= denom_[k];
    b.spec[k][1] *= denom_[k];
  }
  fftw_execute_dft_c2r(bwd_, b.spec, b.real);
  std::copy(b.real, b.real + n, rhs.data());
}

void PatchSolver::solve_buffer(int t, Field& out) const {
  const auto& b = buf_[t];
  const std::size_t n = std::size_t(L_) * L_, nh = std::size_t(L_) * (L_ / 2 + 1);
  fftw_execute_dft_r2c(fwd_, b.real, b.spec);
  for (std::size_t k = 0; k < nh; ++k) {
    b.spec[k][0] *= denom_[k];
    b.spec[k][1] *= denom_[k];
  }
  fftw_execute_dft_c2r(bwd_, b.spec, b.real);
  out.resize(n);
  std::copy(b.real, b.real + n, out.data());
}

void PatchSolver::transforms_only(Field& data, int t) const {
  const auto& b = buf_[t];
  const std::size_t n = std::size_t(L_) * L_;
  std::copy(data.data(), data.data() + n, b.real);
  fftw_execute_dft_r2c(fwd_, b.real, b.spec);
  fftw_execute_dft_c2r(bwd_, b.spec, b.real);
  std::copy(b.real, b.real + n, data.data());
}

}  // namespace cellfield::solver
