#include "cellfield/analysis/kymograph.hpp"

#include <cmath>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame.hpp"

namespace cellfield::analysis {

KymographBuilder::KymographBuilder(const Vec2& centre, double dr, double r_max) {
  if (!(dr > 0) || !(r_max > 0)) throw Error("kymograph bin width and radius must be positive");
  k_.centre = centre;
  k_.dr = dr;
  const int nb = std::max(1, int(std::ceil(r_max / dr - 1e-9)));
  for (int b = 0; b < nb; ++b) k_.r.push_back((b + 0.5) * dr);
}

void KymographBuilder::add(const VectorField& v, double time) {
  const io::Grid& g = v.grid;
  const std::size_t nb = k_.r.size();
  std::vector<double> sr(nb, 0), st(nb, 0), rs(nb, 0);
  KymographRow row;
  row.n.assign(nb, 0);
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) {
      const std::size_t k = std::size_t(iy) * g.nx + ix;
      if (!std::isfinite(v.vx[k]) || !std::isfinite(v.vy[k])) continue;
      const Vec2 d = displacement(k_.centre, {ix * g.h, iy * g.h}, g);
      const double r = std::hypot(d[0], d[1]);
      if (r == 0) continue;
      const std::size_t b = std::size_t(r / k_.dr);
      if (b >= nb) continue;
      const double er0 = d[0] / r, er1 = d[1] / r;
      sr[b] += v.vx[k] * er0 + v.vy[k] * er1;
      st[b] += -v.vx[k] * er1 + v.vy[k] * er0;
      rs[b] += r;
      row.n[b]++;
    }
  row.v_r.assign(nb, io::kNaN);
  row.v_theta.assign(nb, io::kNaN);
  row.r_mean.assign(nb, io::kNaN);
  for (std::size_t b = 0; b < nb; ++b)
    if (row.n[b] > 0) {
      row.v_r[b] = sr[b] / double(row.n[b]);
      row.v_theta[b] = st[b] / double(row.n[b]);
      row.r_mean[b] = rs[b] / double(row.n[b]);
    }
  k_.time.push_back(time);
  k_.rows.push_back(std::move(row));
}

double angular_velocity(const std::vector<Vec2>& c, const std::vector<Vec2>& v, const Vec2& o, const io::Grid& g) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(v[i][0]) || !std::isfinite(v[i][1])) continue;
    const Vec2 d = displacement(o, c[i], g);
    num += d[0] * v[i][1] - d[1] * v[i][0];
    den += d[0] * d[0] + d[1] * d[1];
  }
  return den > 0 ? num / den : io::kNaN;
}

double rigid_rotation_fraction(const std::vector<Vec2>& c, const std::vector<Vec2>& v, const Vec2& o,
                               const io::Grid& g) {
  double cross = 0, r2 = 0, v2 = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(v[i][0]) || !std::isfinite(v[i][1])) continue;
    const Vec2 d = displacement(o, c[i], g);
    cross += d[0] * v[i][1] - d[1] * v[i][0];
    r2 += d[0] * d[0] + d[1] * d[1];
    v2 += v[i][0] * v[i][0] + v[i][1] * v[i][1];
  }
  return r2 > 0 && v2 > 0 ? cross * cross / (r2 * v2) : io::kNaN;
}

}  // namespace cellfield::analysis
