#pragma once
// Fourth-order central first differences on a periodic L x L patch, times 12 h:
// 8 (f[+1] - f[-1]) - (f[+2] - f[-2]) along x (index a) or y (index b).
namespace cellfield::solver::central4 {

inline double dx12h(const double* f, int L, int a, int b) {
  const double* r = f + b * L;
  auto at = [&](int k) { return r[k < 0 ? k + L : (k >= L ? k - L : k)]; };
  return 8.0 * (at(a + 1) - at(a - 1)) - (at(a + 2) - at(a - 2));
}
inline double dy12h(const double* f, int L, int a, int b) {
  auto at = [&](int k) { return f[(k < 0 ? k + L : (k >= L ? k - L : k)) * L + a]; };
  return 8.0 * (at(b + 1) - at(b - 1)) - (at(b + 2) - at(b - 2));
}

}  // namespace cellfield::solver::central4
