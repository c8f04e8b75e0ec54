#pragma once
// Set-ups shared by the model tests.
#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "sim_helpers.hpp"

namespace cellfield::test {

// An ellipse with semi-axes (ra, rb), the ra axis at angle `angle`, centre (x, y):
// phi = tanh(n / (sqrt 2 eps)) with n ~ (1 - rho) min(ra, rb), rho the
// elliptic radius (a signed-distance surrogate, exact on the axes' ends).
inline solver::CellState ellipse_cell(const solver::SimConfig& cfg, double x, double y, double ra, double rb,
                                      double angle) {
  solver::CellState s = solver::make_disc_cell({x, y, std::min(ra, rb)}, cfg);
  const int L = cfg.patch;
  const double k = 1.0 / (std::sqrt(2.0) * cfg.eps);
  const double c = std::cos(angle), sn = std::sin(angle);
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double rx = s.patch.x(a, cfg.grid) - x, ry = s.patch.y(b, cfg.grid) - y;
      const double u = c * rx + sn * ry, v = -sn * rx + c * ry;
      const double rho = std::sqrt((u / ra) * (u / ra) + (v / rb) * (v / rb));
      s.patch.phi[b * L + a] = std::tanh((1.0 - rho) * std::min(ra, rb) * k);
    }
  return s;
}

// Mean of f over the patch points where pred(phi, k) holds.
template <class Pred>
double mean_where(const solver::CellState& c, const solver::Field& f, Pred pred) {
  double s = 0;
  long n = 0;
  for (Eigen::Index k = 0; k < f.size(); ++k)
    if (pred(c.patch.phi[k], k)) {
      s += f[k];
      ++n;
    }
  return n ? s / n : std::nan("");
}

}  // namespace cellfield::test
