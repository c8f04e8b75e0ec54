#include "kernels.hpp"

#include <cmath>

namespace cellfield::solver::kernels {

void interaction_functions(const double* __restrict phi, int n, double cB, double* __restrict w, double* __restrict dw,
                           double* __restrict B, double* __restrict dB, double* __restrict d2w) {
  constexpr double lo = -1.0 + 1e-12, hi = 1.0 - 1e-12;
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    const double p = phi[i];
    const double q = p < lo ? lo : (p > hi ? hi : p);
    const double a = std::log((1.0 + q) / (1.0 - q));  // 2 artanh(q)
    const double g = 1.0 / (1.0 - q * q);
    const double ww = std::exp(-0.5 * a * a);
    w[i] = ww;
    dw[i] = -2.0 * a * g * ww;
    const double s = p * p - 1.0;
    B[i] = 0.25 * cB * s * s;
    dB[i] = cB * (p * s);
  }
  if (d2w) {
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double p = phi[i];
      const double q = p < lo ? lo : (p > hi ? hi : p);
      const double a = std::log((1.0 + q) / (1.0 - q));
      const double g = 1.0 / (1.0 - q * q);
      d2w[i] = 4.0 * w[i] * g * g * (a * a - q * a - 1.0);
    }
  }
}

}  // namespace cellfield::solver::kernels
