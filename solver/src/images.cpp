// The correction for the patch's periodic images (images.hpp; docs/numerics.md,
// "The patch's periodic images").
#include "images.hpp"

#include <algorithm>
#include <cmath>

namespace cellfield::solver {

std::array<double, 2> first_moment(const Field& d, int L, double h) {
  double sx = 0, sy = 0;
  const double c = 0.5 * (L - 1);
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double v = d[b * L + a];
      sx += (a - c) * v;
      sy += (b - c) * v;
    }
  return {sx * h * h * h, sy * h * h * h};
}

std::array<double, 2> lattice_quadratic(double a, double b) {
  // The periodic Green's function of an a x b lattice is, up to a constant,
  // (1/(2 pi)) ln |theta_1(pi z / a, q)| - y^2 / (2 a b) with z = x + i y and
  // q = exp(-pi b / a). Expanding theta_1 about 0, with the identity
  // theta_1'''(0) / theta_1'(0) = -1 + 24 sum_n q^(2n) / (1 - q^(2n))^2 = 6 c,
  // gives alpha_x = -c pi / (2 a^2), and alpha_x + alpha_y = 1 / (2 a b). The
  // series runs along the longer period (q <= exp(-pi)), so a few terms reach
  // round-off.
  const bool swap = b < a;
  if (swap) std::swap(a, b);
  const double q2 = std::exp(-2.0 * M_PI * b / a);
  double sum = 0, qn = 1;
  for (int n = 1; n <= 60; ++n) {
    qn *= q2;
    const double t = qn / ((1.0 - qn) * (1.0 - qn));
    sum += t;
    if (t < 1e-18 * sum) break;
  }
  const double c = (-1.0 + 24.0 * sum) / 6.0;
  const double ax = -c * M_PI / (2.0 * a * a), ay = 1.0 / (2.0 * a * b) - ax;
  return swap ? std::array<double, 2>{ay, ax} : std::array<double, 2>{ax, ay};
}

std::array<double, 2> image_field(const std::array<double, 2>& p, int L, const io::Grid& g) {
  if (L >= g.nx && L >= g.ny) return {0, 0};  // the patch is the box
  const double side = L * g.h;
  const double own = 1.0 / (4.0 * side * side);  // the square patch's lattice: the same along x and y
  const auto box = lattice_quadratic(g.lx(), g.ly());
  return {-2.0 * (own - box[0]) * p[0], -2.0 * (own - box[1]) * p[1]};
}

double seam_taper(const Field& phi, int L, double full_gap) {
  int a0 = L, a1 = -1, b0 = L, b1 = -1;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a)
      if (phi[b * L + a] > -0.9) {
        a0 = std::min(a0, a);
        a1 = std::max(a1, a);
        b0 = std::min(b0, b);
        b1 = std::max(b1, b);
      }
  if (a1 < 0) return 0.0;
  const double gap = std::min({a0, b0, L - 1 - a1, L - 1 - b1});
  const double g1 = full_gap > 0 ? full_gap : L / 8.0, g0 = g1 / 2;
  return std::clamp((gap - g0) / (g1 - g0), 0.0, 1.0);
}

void add_image_source(double* out, int L, double h, const std::array<double, 2>& field, double te) {
  // A jump J of mu from the last column to the first (going +x across the
  // seam) adds +J/h^2 to the 5-point Laplacian on the last column, -J/h^2 on
  // the first; the same for the rows.
  const double cx = te * field[0] * L / h, cy = te * field[1] * L / h;
  if (cx == 0 && cy == 0) return;
  for (int b = 0; b < L; ++b) {
    out[b * L + L - 1] += cx;
    out[b * L] -= cx;
  }
  for (int a = 0; a < L; ++a) {
    out[(L - 1) * L + a] += cy;
    out[a] -= cy;
  }
}

}  // namespace cellfield::solver
