#include "spectral_solver.hpp"

#include <algorithm>
#include <cmath>

namespace cellfield::solver {

namespace {
// Imaginary part of the symbol of (8 (f[+1] - f[-1]) - (f[+2] - f[-2])) / (12 h)
// for the mode exp(i theta a).
double central4_symbol(double theta, double h) { return (8.0 * std::sin(theta) - std::sin(2.0 * theta)) / (6.0 * h); }
}  // namespace

SpectralSolver::SpectralSolver(int L, double h, int n_threads) : L_(L), fft_(L, n_threads) {
  const int Lh = L / 2 + 1;
  K_.resize(std::size_t(L) * Lh);
  sx_.resize(Lh);
  sy_.resize(L);
  for (int n = 0; n < Lh; ++n) sx_[n] = central4_symbol(2.0 * M_PI * n / L, h);
  for (int m = 0; m < L; ++m) sy_[m] = central4_symbol(2.0 * M_PI * m / L, h);
  for (int m = 0; m < L; ++m) {
    const double s2 = std::sin(M_PI * m / L);
    for (int n = 0; n < Lh; ++n) {
      const double s1 = std::sin(M_PI * n / L);
      K_[std::size_t(m) * Lh + n] = 4.0 / (h * h) * (s1 * s1 + s2 * s2);
    }
  }
}

void SpectralSolver::solve_buffer(int t, const Coefficients& c, Field& out) const {
  const int L = L_, Lh = L / 2 + 1;
  const double norm = 1.0 / (double(L) * L);
  fft_.forward(t);
  fftw_complex* spec = fft_.spectrum(t);
  const bool advect = c.ax != 0.0 || c.ay != 0.0;
  for (int m = 0; m < L; ++m) {
    const double* K = K_.data() + std::size_t(m) * Lh;
    fftw_complex* s = spec + std::size_t(m) * Lh;
    if (!advect) {
      for (int n = 0; n < Lh; ++n) {
        const double d = norm / (1.0 + c.a1 * K[n] + c.a2 * K[n] * K[n]);
        s[n][0] *= d;
        s[n][1] *= d;
      }
    } else {
      const double ey = c.ay * sy_[m];
      for (int n = 0; n < Lh; ++n) {
        // Multiply by 1 / (d + i e) = (d - i e) / (d^2 + e^2).
        const double d = 1.0 + c.a1 * K[n] + c.a2 * K[n] * K[n], e = c.ax * sx_[n] + ey;
        const double q = norm / (d * d + e * e);
        const double re = s[n][0], im = s[n][1];
        s[n][0] = (re * d + im * e) * q;
        s[n][1] = (im * d - re * e) * q;
      }
    }
  }
  fft_.backward(t);
  out.resize(fft_.points());
  std::copy(fft_.real(t), fft_.real(t) + fft_.points(), out.data());
}

void SpectralSolver::solve(Field& rhs, int t, const Coefficients& c) const {
  std::copy(rhs.data(), rhs.data() + rhs.size(), fft_.real(t));
  solve_buffer(t, c, rhs);
}

}  // namespace cellfield::solver
