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

// out -= kx dx12h(phi) + ky dy12h(phi) at every point (a uniform velocity
// (kx, ky), already divided by 12 h); the periodic wrap only near the edges.
inline void subtract_uniform_advection12h(const Field& phi, double kx, double ky, int L, Field& out) {
  const double* p = phi.data();
  for (int b = 0; b < L; ++b) {
    if (b < 2 || b >= L - 2) {
      for (int a = 0; a < L; ++a) out[b * L + a] -= kx * dx12h(p, L, a, b) + ky * dy12h(p, L, a, b);
      continue;
    }
    const double *r = p + b * L, *rm1 = r - L, *rp1 = r + L, *rm2 = r - 2 * L, *rp2 = r + 2 * L;
    double* o = out.data() + b * L;
    for (int a = 0; a < 2; ++a) o[a] -= kx * dx12h(p, L, a, b) + ky * dy12h(p, L, a, b);
    for (int a = 2; a < L - 2; ++a)
      o[a] -= kx * (8.0 * (r[a + 1] - r[a - 1]) - (r[a + 2] - r[a - 2])) +
              ky * (8.0 * (rp1[a] - rm1[a]) - (rp2[a] - rm2[a]));
    for (int a = L - 2; a < L; ++a) o[a] -= kx * dx12h(p, L, a, b) + ky * dy12h(p, L, a, b);
  }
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
