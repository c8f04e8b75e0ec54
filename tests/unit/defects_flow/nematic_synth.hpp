#pragma once
// Constructed nematic fields with defects at known places, for the analysis II
// tests and benchmark. Built from geometry only.
#include <cmath>
#include <functional>
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/analysis/nematic_field.hpp"

namespace cellfield::synth {

struct PointDefect {
  double x, y, charge;
};

// theta(x, y) = sum_k q_k atan2(y - y_k, x - x_k) + c, evaluated at coordinates
// unwrapped about `centre` (minimum image on periodic grids), so a cluster of
// defects near the periodic boundary is whole.
inline double director_angle(const std::vector<PointDefect>& d, double c, double x, double y) {
  double t = c;
  for (const PointDefect& p : d) t += p.charge * std::atan2(y - p.y, x - p.x);
  return t;
}

inline analysis::NematicField director_field(const io::Grid& g, const std::function<double(double, double)>& theta,
                                             analysis::Vec2 centre = {0, 0}) {
  analysis::NematicField nf;
  nf.grid = g;
  const std::size_t n = std::size_t(g.size());
  nf.s11.resize(n);
  nf.s12.resize(n);
  nf.coverage.assign(n, 1.0);
  nf.valid.assign(n, 1);
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) {
      analysis::Vec2 p{ix * g.h, iy * g.h};
      if (g.periodic) {
        const analysis::Vec2 d = analysis::displacement(centre, p, g);
        p = {centre[0] + d[0], centre[1] + d[1]};
      }
      const double t = theta(p[0], p[1]);
      nf.s11[std::size_t(iy) * g.nx + ix] = std::cos(2 * t);
      nf.s12[std::size_t(iy) * g.nx + ix] = std::sin(2 * t);
    }
  return nf;
}

// Angle difference wrapped into (-pi, pi].
inline double angle_diff(double a, double b) {
  double d = std::remainder(a - b, 2 * M_PI);
  return d;
}

}  // namespace cellfield::synth
