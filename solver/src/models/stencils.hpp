#pragma once
// Finite-difference stencils on a periodic L x L patch, shared by the models.
// Central differences for first derivatives (their adjoint is minus
// themselves, so energies built from them have exact discrete variations) and
// forward differences for |grad f|^2 (whose variation is -Lap5, the operator
// the implicit solves use).
#include <omp.h>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <cmath>
#include <vector>

#include "cellfield/solver/cell_patch.hpp"

namespace cellfield::solver::stencil {

// d/dx and d/dy by central differences (spacing h), periodic on the patch.
inline void dx(const Field& f, int L, double h, Field& out) {
  out.resize(L * L);
  const double c = 0.5 / h;
  for (int b = 0; b < L; ++b) {
    const double* r = f.data() + b * L;
    double* o = out.data() + b * L;
    o[0] = c * (r[1] - r[L - 1]);
    for (int a = 1; a < L - 1; ++a) o[a] = c * (r[a + 1] - r[a - 1]);
    o[L - 1] = c * (r[0] - r[L - 2]);
  }
}

inline void dy(const Field& f, int L, double h, Field& out) {
  out.resize(L * L);
  const double c = 0.5 / h;
  for (int b = 0; b < L; ++b) {
    const double* up = f.data() + ((b + 1) % L) * L;
    const double* dn = f.data() + ((b + L - 1) % L) * L;
    double* o = out.data() + b * L;
    for (int a = 0; a < L; ++a) o[a] = c * (up[a] - dn[a]);
  }
}

// sum over the patch of (f(x + h e_x) - f(x))^2 + (f(x + h e_y) - f(x))^2:
// h^2 * int |grad f|^2 in the forward-difference discretisation.
inline double forward_grad_sq(const Field& f, int L) {
  double s = 0.0;
  for (int b = 0; b < L; ++b) {
    const double* r = f.data() + b * L;
    const double* up = f.data() + ((b + 1) % L) * L;
    for (int a = 0; a < L; ++a) {
      const double ex = r[a + 1 == L ? 0 : a + 1] - r[a], ey = up[a] - r[a];
      s += ex * ex + ey * ey;
    }
  }
  return s;
}

// Cell weight in [0, 1] for means and for the elongation model's interpolated
// field: (1 + phi)/2 rescaled so that it vanishes for phi <= -0.98. The far
// field of a conserved phase field sits near -0.994, not -1; (1 + phi)/2 would
// leave a weight of ~0.003 over the whole patch and put a jump where the patch
// ends (docs/models.md).
constexpr double kWeightFloor = -0.98;
inline double weight(double phi) {
  return phi <= kWeightFloor ? 0.0 : std::min(1.0, (phi - kWeightFloor) / (1.0 - kWeightFloor));
}

// Weighted mean of (fx, fy) over the cell (weight `weight(phi)`).
inline std::array<double, 2> weighted_mean(const Field& phi, const Field& fx, const Field& fy) {
  double sw = 0, sx = 0, sy = 0;
  for (Eigen::Index k = 0; k < phi.size(); ++k) {
    const double w = weight(phi[k]);
    sw += w;
    sx += w * fx[k];
    sy += w * fy[k];
  }
  if (sw <= 0) return {0.0, 0.0};
  return {sx / sw, sy / sw};
}

// Per-thread scratch arrays for the models' const member functions, which the
// stepper calls from inside its OpenMP loops (one set per thread number).
class Scratch {
 public:
  Scratch(int n_arrays, int L) : n_(n_arrays), L_(L), sets_(std::max(1, omp_get_max_threads())) {
    for (auto& s : sets_) s.assign(n_, Field::Zero(L * L));
  }
  std::vector<Field>& get() const {
    const int t = omp_get_thread_num();
    if (t >= int(sets_.size())) throw std::logic_error("stencil::Scratch: more threads than at construction");
    return sets_[t];
  }

 private:
  int n_, L_;
  mutable std::vector<std::vector<Field>> sets_;
};

}  // namespace cellfield::solver::stencil
