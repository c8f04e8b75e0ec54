// The confinement energy F_CO = (1/Co) sum_i int B(phi_i) w(phi_delta): the
// cell-cell repulsion of F_INT with a fixed wall phase field phi_delta =
// tanh(d / (sqrt 2 eps)), d the signed distance to the wall (negative inside).
// w(phi_delta) = exp(-2 artanh(phi_delta)^2) = exp(-d^2 / eps^2) is evaluated
// from d directly (no clamping needed). mu_i gets (1/Co) B'(phi_i) w(phi_delta);
// the wall does not move, so there is no second term.
//
// Stiffness: d mu / d phi = (1/Co) B''(phi) w reaches (1/Co) 2 cB = 7070 (Co =
// 0.004) where a cell's far field (phi ~ -1) lies on the wall, four times the
// ~1600 that the step's implicit linear part 2/(eps Ca) + S absorbs (docs/
// numerics.md); the explicit term then blows up within a few steps. The term
// therefore treats c_co phi implicitly (reported as implicit_linear) and
// subtracts it explicitly, with c_co = max(0, cB/Co - S - 2/(eps Ca)): the
// scheme is unchanged in its fixed points but damped like a larger S
// (docs/models.md: this lowers the accurate time step). The implicit scheme
// does not need it (its fixed-point iteration is stable without it) and is
// harmed by it: the larger shift slows the iteration everywhere in the patch,
// so that the same update tolerance leaves a larger error (measured, cell
// against the wall: 5.2 % of R with it, 0.2 % without; docs/numerics.md).
#include "confinement.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "cellfield/io/label_image.hpp"

namespace cellfield::solver {

namespace {

// 1-D squared distance transform (Felzenszwalb & Huttenlocher): out[q] =
// min_p (q - p)^2 + f[p], f = 0 on sites, +inf elsewhere.
void dt1d(const std::vector<double>& f, std::vector<double>& out, std::vector<int>& v, std::vector<double>& z) {
  const int n = int(f.size());
  const double inf = std::numeric_limits<double>::infinity();
  out.assign(n, inf);
  v.assign(n, 0);
  z.assign(n + 1, 0.0);
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      continue;
    }
    double s;
    while (true) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[k] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    if (s <= z[k]) {  // k == 0 and the new parabola wins everywhere
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  if (k < 0) return;
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double d = q - v[j];
    out[q] = d * d + f[v[j]];
  }
}

// Squared Euclidean distance (in grid points) from every point to the nearest
// point with site[k] != 0 (+inf when there is none).
std::vector<double> edt2(const std::vector<unsigned char>& site, int nx, int ny) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> g(std::size_t(nx) * ny);
  std::vector<double> f, out, z;
  std::vector<int> v;
  f.resize(ny);
  for (int x = 0; x < nx; ++x) {  // columns
    for (int y = 0; y < ny; ++y) f[y] = site[std::size_t(y) * nx + x] ? 0.0 : inf;
    dt1d(f, out, v, z);
    for (int y = 0; y < ny; ++y) g[std::size_t(y) * nx + x] = out[y];
  }
  f.resize(nx);
  for (int y = 0; y < ny; ++y) {  // rows
    for (int x = 0; x < nx; ++x) f[x] = g[std::size_t(y) * nx + x];
    dt1d(f, out, v, z);
    for (int x = 0; x < nx; ++x) g[std::size_t(y) * nx + x] = out[x];
  }
  return g;
}

class ConfinementTerm final : public EnergyTerm {
 public:
  explicit ConfinementTerm(const SimConfig& cfg)
      : grid_(cfg.grid), co_(cfg.confinement.Co), cb_(3.0 / (cfg.eps * std::sqrt(2.0))) {
    const double cB = cb_;
    if (cfg.scheme != Scheme::Implicit) stab_ = std::max(0.0, cB / co_ - cfg.stab - 2.0 / (cfg.eps * cfg.Ca));
    const auto d = confinement_distance(cfg);
    wall_.resize(d.size());
    allowed_.resize(d.size());
    for (std::size_t k = 0; k < d.size(); ++k) {
      wall_[k] = std::exp(-d[k] * d[k] / (cfg.eps * cfg.eps));
      allowed_[k] = d[k] < 0 ? 1 : 0;
    }
  }
  std::string name() const override { return "confinement"; }
  double implicit_linear() const override { return stab_; }
  void add_explicit_mu(const CellView& c, Field& mu) const override {
    if (stab_ > 0) mu -= stab_ * c.cell.patch.phi;
    const auto& pl = c.cell.patch.placement();
    const int L = c.cell.patch.size();
    for (int b = 0; b < L; ++b) {
      const double* row = wall_.data() + std::size_t(pl.global_y(b, grid_)) * grid_.nx;
      for (int a = 0; a < L; ++a) mu[b * L + a] += c.work.dB[b * L + a] * row[pl.global_x(a, grid_)] / co_;
    }
  }
  // (1/Co) B''(phi) w(phi_delta), B'' = cB (3 phi^2 - 1) (the -stab phi above
  // and its implicit +stab phi cancel).
  void add_local_jacobian(const CellView& c, Field& jac) const override {
    const auto& pl = c.cell.patch.placement();
    const Field& phi = c.cell.patch.phi;
    const int L = c.cell.patch.size();
    for (int b = 0; b < L; ++b) {
      const double* row = wall_.data() + std::size_t(pl.global_y(b, grid_)) * grid_.nx;
      for (int a = 0; a < L; ++a) {
        const double p = phi[b * L + a];
        jac[b * L + a] += cb_ * (3.0 * p * p - 1.0) * row[pl.global_x(a, grid_)] / co_;
      }
    }
  }
  double energy(const CellView& c) const override {
    const auto& pl = c.cell.patch.placement();
    const int L = c.cell.patch.size();
    double e = 0.0;
    for (int b = 0; b < L; ++b) {
      const double* row = wall_.data() + std::size_t(pl.global_y(b, grid_)) * grid_.nx;
      for (int a = 0; a < L; ++a) e += c.work.B[b * L + a] * row[pl.global_x(a, grid_)];
    }
    return e * grid_.h * grid_.h / co_;
  }
  void describe(io::TrajectoryLayout& layout) const override { layout.allowed = allowed_; }

 private:
  io::Grid grid_;
  double co_, cb_, stab_ = 0.0;
  std::vector<double> wall_;
  std::vector<unsigned char> allowed_;
};

}  // namespace

std::vector<double> confinement_distance(const SimConfig& cfg) {
  // Computed once per configuration (SimConfig::from); its copies share it.
  if (cfg.confinement.distance) return *cfg.confinement.distance;
  const auto& cf = cfg.confinement;
  const int nx = cfg.grid.nx, ny = cfg.grid.ny;
  const double h = cfg.grid.h;
  std::vector<double> d;
  switch (cf.kind) {
    case ConfinementKind::None:
      return d;
    case ConfinementKind::Circle:
    case ConfinementKind::Square: {
      d.resize(std::size_t(nx) * ny);
      const bool circle = cf.kind == ConfinementKind::Circle;
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const double rx = std::abs(x * h - cf.cx), ry = std::abs(y * h - cf.cy);
          d[std::size_t(y) * nx + x] = (circle ? std::hypot(rx, ry) : std::max(rx, ry)) - cf.radius;
        }
      return d;
    }
    case ConfinementKind::Mask: {
      const io::LabelImage img = io::read_label_image(cf.mask);
      if (img.nx < 1 || img.ny < 1) throw InputError(fmt::format("{}: empty mask image (confinement.mask)", cf.mask));
      std::vector<unsigned char> in(std::size_t(nx) * ny), out(in.size());
      for (int y = 0; y < ny; ++y) {
        const int py = std::min(img.ny - 1, int(std::int64_t(y) * img.ny / ny));
        for (int x = 0; x < nx; ++x) {
          const int px = std::min(img.nx - 1, int(std::int64_t(x) * img.nx / nx));
          const bool inside = img.at(px, py) != 0;
          in[std::size_t(y) * nx + x] = inside;
          out[std::size_t(y) * nx + x] = !inside;
        }
      }
      const auto to_in = edt2(in, nx, ny), to_out = edt2(out, nx, ny);
      d.resize(in.size());
      bool any_in = false, any_out = false;
      for (std::size_t k = 0; k < in.size(); ++k) {
        any_in = any_in || in[k];
        any_out = any_out || out[k];
        d[k] = in[k] ? -(std::sqrt(to_out[k]) - 0.5) * h : (std::sqrt(to_in[k]) - 0.5) * h;
      }
      if (!any_in)
        throw InputError(fmt::format("{}: the mask has no inside (nonzero) pixel (confinement.mask)", cf.mask));
      if (!any_out)
        for (auto& x : d) x = -1e30;  // all inside: no wall
      return d;
    }
  }
  return d;
}

std::unique_ptr<EnergyTerm> make_confinement_term(const SimConfig& cfg) {
  return std::make_unique<ConfinementTerm>(cfg);
}

}  // namespace cellfield::solver
