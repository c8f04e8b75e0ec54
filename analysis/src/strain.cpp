#include "cellfield/analysis/strain.hpp"

#include <cmath>

#include "cellfield/io/error.hpp"

namespace cellfield::analysis {

StrainAverager::StrainAverager(double box, int n) {
  if (!(box > 0) || n < 1) throw Error("strain box and resolution must be positive");
  sum_.box = box;
  sum_.n = n;
  for (int i = 0; i < n; ++i) sum_.coord.push_back(-0.5 * box + (i + 0.5) * box / n);
  sum_.exy.assign(std::size_t(n) * n, 0.0);
  sum_.eyy.assign(std::size_t(n) * n, 0.0);
  sum_.exx.assign(std::size_t(n) * n, 0.0);
}

int StrainAverager::add(const StrainRate& e, const std::vector<Defect>& defects) {
  const int n = sum_.n;
  int used = 0;
  std::vector<double> xy(std::size_t(n) * n), yy(xy.size()), xx(xy.size());
  for (const Defect& d : defects) {
    if (d.charge != 0.5 || !std::isfinite(d.axis)) continue;
    const double c = std::cos(d.axis), s = std::sin(d.axis);
    const Vec2 eeta{c, s}, exi{s, -c};
    bool ok = true;
    for (int j = 0; j < n && ok; ++j)
      for (int i = 0; i < n && ok; ++i) {
        const double xi = sum_.coord[std::size_t(i)], eta = sum_.coord[std::size_t(j)];
        const double x = d.position[0] + xi * exi[0] + eta * eeta[0];
        const double y = d.position[1] + xi * exi[1] + eta * eeta[1];
        const double a = sample_bilinear(e.exx, e.grid, x, y);
        const double b = sample_bilinear(e.exy, e.grid, x, y);
        const double cc = sample_bilinear(e.eyy, e.grid, x, y);
        if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(cc)) {
          ok = false;
          break;
        }
        auto quad = [&](const Vec2& u, const Vec2& v) {
          return u[0] * (a * v[0] + b * v[1]) + u[1] * (b * v[0] + cc * v[1]);
        };
        const std::size_t k = std::size_t(j) * n + i;
        xy[k] = quad(exi, eeta);
        yy[k] = quad(eeta, eeta);
        xx[k] = quad(exi, exi);
      }
    if (!ok) continue;
    for (std::size_t k = 0; k < xy.size(); ++k) {
      sum_.exy[k] += xy[k];
      sum_.eyy[k] += yy[k];
      sum_.exx[k] += xx[k];
    }
    ++sum_.n_defects;
    ++used;
  }
  return used;
}

StrainMap StrainAverager::result() const {
  StrainMap m = sum_;
  const double f = m.n_defects > 0 ? 1.0 / double(m.n_defects) : io::kNaN;
  for (std::size_t k = 0; k < m.exy.size(); ++k) {
    m.exy[k] *= f;
    m.eyy[k] *= f;
    m.exx[k] *= f;
  }
  return m;
}

io::Table strain_map_table(const StrainMap& m) {
  io::Table map({"xi", "eta", "E_xy", "E_yy", "E_xx"});
  for (int j = 0; j < m.n; ++j)
    for (int i = 0; i < m.n; ++i) {
      const std::size_t k = std::size_t(j) * m.n + i;
      map.add_row({m.coord[std::size_t(i)], m.coord[std::size_t(j)], m.exy[k], m.eyy[k], m.exx[k]});
    }
  return map;
}

io::Hdf5Arrays strain_map_hdf5(const StrainMap& m) {
  const std::size_t n = std::size_t(m.n);
  io::Hdf5Arrays doc;
  doc.arrays = {{"E_xy", {n, n}, m.exy}, {"E_yy", {n, n}, m.eyy}, {"E_xx", {n, n}, m.exx}, {"coord", {n}, m.coord}};
  doc.integer_attributes = {{"n_defects", m.n_defects}};
  doc.real_attributes = {{"box", m.box}};
  return doc;
}

}  // namespace cellfield::analysis
