#include "cellfield/analysis/defects.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

namespace cellfield::analysis {

namespace {

using cd = std::complex<double>;

// Indices of the corner (ix + dx, iy + dy) of a plaquette; false when it
// leaves a bounded grid.
bool corner(const io::Grid& g, int ix, int iy, int& kx, int& ky) {
  if (g.periodic) {
    kx = io::wrap_index(ix, g.nx);
    ky = io::wrap_index(iy, g.ny);
    return true;
  }
  kx = ix, ky = iy;
  return ix >= 0 && iy >= 0 && ix < g.nx && iy < g.ny;
}

bool plaquette(const NematicField& nf, int ix, int iy, cd f[4]) {
  static const int dx[4] = {0, 1, 1, 0}, dy[4] = {0, 0, 1, 1};  // counterclockwise
  for (int c = 0; c < 4; ++c) {
    int kx, ky;
    if (!corner(nf.grid, ix + dx[c], iy + dy[c], kx, ky)) return false;
    if (!nf.valid[std::size_t(ky) * nf.grid.nx + kx]) return false;
    f[c] = nf.f(kx, ky);
  }
  return true;
}

Vec2 wrap_position(const io::Grid& g, Vec2 p) {
  if (g.periodic) {
    p[0] -= g.lx() * std::floor(p[0] / g.lx());
    p[1] -= g.ly() * std::floor(p[1] / g.ly());
    if (p[0] >= g.lx()) p[0] = 0;
    if (p[1] >= g.ly()) p[1] = 0;
  }
  return p;
}

bool same_point(const Vec2& a, const Vec2& b, const io::Grid& g, double tol) {
  const Vec2 d = displacement(a, b, g);
  return d[0] * d[0] + d[1] * d[1] <= tol * tol;
}

}  // namespace

double wrap_angle(double a) {
  a = std::remainder(a, 2 * M_PI);
  if (a <= -M_PI) a += 2 * M_PI;
  return a;
}

double defect_axis(const NematicField& nf, const Vec2& r, double charge, double radius) {
  constexpr int kSamples = 32;
  cd c_plus = 0, c_minus = 0;
  for (int s = 0; s < kSamples; ++s) {
    const double phi = 2 * M_PI * (s + 0.5) / kSamples;
    const double x = r[0] + radius * std::cos(phi), y = r[1] + radius * std::sin(phi);
    const double a = sample_bilinear(nf.s11, nf.grid, x, y);
    const double b = sample_bilinear(nf.s12, nf.grid, x, y);
    if (std::isnan(a) || std::isnan(b)) return io::kNaN;
    const cd f(a, b);
    c_plus += f * std::polar(1.0, -phi);
    c_minus += f * std::polar(1.0, phi);
  }
  if (charge == 0.5) return wrap_angle(std::arg(c_plus) + M_PI);
  if (charge == -0.5) {
    double a = std::arg(c_minus) / 3;  // in (-pi/3, pi/3]
    const double third = 2 * M_PI / 3;
    a = std::fmod(a, third);
    if (a < 0) a += third;
    if (a >= third) a -= third;
    return a;
  }
  return io::kNaN;
}

std::vector<Defect> find_defects(const NematicField& nf, DefectMethod method, const DefectOptions& opts) {
  const io::Grid& g = nf.grid;
  const double h = g.h;
  const int px = g.periodic ? g.nx : g.nx - 1, py = g.periodic ? g.ny : g.ny - 1;
  std::vector<Defect> out;
  for (int iy = 0; iy < py; ++iy)
    for (int ix = 0; ix < px; ++ix) {
      cd f[4];
      if (!plaquette(nf, ix, iy, f)) continue;
      if (method == DefectMethod::winding) {
        double w = 0;
        for (int c = 0; c < 4; ++c) {
          const cd a = f[c], b = f[(c + 1) % 4];
          if (a == 0.0 || b == 0.0) {
            w = io::kNaN;  // the director is undefined at a corner
            break;
          }
          w += std::arg(b / a);  // change of 2 theta, in (-pi, pi]
        }
        if (std::isnan(w)) continue;
        const double charge = std::round(w / (2 * M_PI)) / 2;  // w / (2 pi) of 2 theta -> / 2
        if (charge == 0) continue;
        Defect d;
        d.position = wrap_position(g, {(ix + 0.5) * h, (iy + 0.5) * h});
        d.charge = charge;
        d.ix = ix, d.iy = iy;
        out.push_back(d);
      } else {
        // Triangles (00, 10, 11) and (00, 11, 01); both counterclockwise with
        // Jacobian determinant h^2 > 0, so sign(delta) = sign(det).
        static const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
        static const double cx[4] = {0, 1, 1, 0}, cy[4] = {0, 0, 1, 1};
        for (const auto& t : tri) {
          const cd f0 = f[t[0]], d1 = f[t[1]] - f0, d2 = f[t[2]] - f0;
          const double det = d1.real() * d2.imag() - d2.real() * d1.imag();
          if (det == 0) continue;
          // f0 + l1 d1 + l2 d2 = 0
          const double l1 = (-f0.real() * d2.imag() + d2.real() * f0.imag()) / det;
          const double l2 = (-d1.real() * f0.imag() + f0.real() * d1.imag()) / det;
          const double l0 = 1 - l1 - l2;
          // A zero on an edge shared by two triangles (a symmetry line of the
          // field on a grid line) comes out with a barycentric coordinate of
          // +-1e-17 in both: accept it within round-off (the merge below keeps
          // it once), or it is lost in both.
          constexpr double kRoundOff = 1e-12;
          if (l0 < -kRoundOff || l1 < -kRoundOff || l2 < -kRoundOff) continue;
          const double u = l1 * (cx[t[1]] - cx[t[0]]) + l2 * (cx[t[2]] - cx[t[0]]);
          const double v = l1 * (cy[t[1]] - cy[t[0]]) + l2 * (cy[t[2]] - cy[t[0]]);
          Defect d;
          d.position = wrap_position(g, {(ix + u) * h, (iy + v) * h});
          d.charge = det > 0 ? 0.5 : -0.5;
          // delta in physical units: d(f)/d(x,y) = d(f)/d(lambda) / h.
          d.delta = det / (h * h);
          d.ix = ix, d.iy = iy;
          out.push_back(d);
        }
      }
    }
  if (method == DefectMethod::degenerate) {
    // A zero on a shared triangle edge or corner is found more than once.
    std::vector<Defect> merged;
    for (const Defect& d : out) {
      bool dup = false;
      for (const Defect& m : merged)
        if (m.charge == d.charge && same_point(m.position, d.position, g, 1e-6 * h)) dup = true;
      if (!dup) merged.push_back(d);
    }
    out.swap(merged);
  }
  const double radius = std::isnan(opts.probe_radius) ? std::max(2 * h, 0.5 * nf.coarse_length) : opts.probe_radius;
  for (Defect& d : out) d.axis = defect_axis(nf, d.position, d.charge, radius);
  std::sort(out.begin(), out.end(), [](const Defect& a, const Defect& b) {
    return a.position[1] != b.position[1] ? a.position[1] < b.position[1] : a.position[0] < b.position[0];
  });
  return out;
}

int count_unmatched(const std::vector<Defect>& a, const std::vector<Defect>& b, const io::Grid& g, double tol) {
  std::vector<char> used(b.size(), 0);
  int unmatched = 0;
  for (const Defect& d : a) {
    bool found = false;
    for (std::size_t j = 0; j < b.size() && !found; ++j)
      if (!used[j] && b[j].charge == d.charge && same_point(d.position, b[j].position, g, tol)) {
        used[j] = 1;
        found = true;
      }
    if (!found) ++unmatched;
  }
  for (char u : used)
    if (!u) ++unmatched;
  return unmatched;
}

}  // namespace cellfield::analysis
