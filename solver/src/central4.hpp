#pragma once
// Fourth-order central first differences on a periodic L x L patch, times 12 h:
// 8 (f[+1] - f[-1]) - (f[+2] - f[-2]) along x (index a) or y (index b).
#include "cellfield/solver/cell_patch.hpp"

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

// 12 h times the advection term of a velocity field (vx, vy) varying over the
// patch: div((1 + phi) v) when conservative (the flux form, whose sum over the
// periodic patch vanishes), else v . grad phi. fx, fy are scratch.
inline void advection12h(const Field& phi, const Field& vx, const Field& vy, bool conservative, int L, Field& fx,
                         Field& fy, Field& out) {
  out.resize(phi.size());
  if (conservative) {
    fx = (1.0 + phi) * vx;
    fy = (1.0 + phi) * vy;
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a) out[b * L + a] = dx12h(fx.data(), L, a, b) + dy12h(fy.data(), L, a, b);
  } else {
    const double* p = phi.data();
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a) {
        const int k = b * L + a;
        out[k] = vx[k] * dx12h(p, L, a, b) + vy[k] * dy12h(p, L, a, b);
      }
  }
}

}  // namespace cellfield::solver::central4
