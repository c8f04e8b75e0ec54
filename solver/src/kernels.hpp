#pragma once
// Hot loops of the step, in one translation unit compiled with -ffast-math so
// that GCC calls glibc's vectorised log/exp (libmvec). Results are still
// deterministic for a given binary and independent of the thread count.
namespace cellfield::solver::kernels {

// w = exp(-2 artanh(p)^2), w' = -4 artanh(p) w / (1 - p^2) (p clamped to
// |p| <= 1 - 1e-12), B = cB (p^2 - 1)^2 / 4, B' = cB (p^3 - p); when d2w is not
// null also w'' = 4 w (4 t^2 - 2 p t - 1) / (1 - p^2)^2, t = artanh(p).
void interaction_functions(const double* phi, int n, double cB, double* w, double* dw, double* B, double* dB,
                           double* d2w);

}  // namespace cellfield::solver::kernels
