// The area constraint: with conserved dynamics each cell keeps its integral of
// phi, but a compressed cell pushes mass into its far field and the area inside
// phi > 0 falls (docs/numerics.md, "Area"). F_A restores it: its chemical
// potential (1/Ar) (A_i - A_i0)/A_i0 s'(phi_i) lives on the interface and moves
// it outward while the cell is below its initial area, drawing the mass back
// from the far field. A_i0 is the cell's smooth area when the run starts.
#include "area.hpp"

#include <algorithm>
#include <cmath>

namespace cellfield::solver {

namespace {
inline double step01(double phi) { return std::clamp(0.5 * (1.0 + phi), 0.0, 1.0); }
}  // namespace

double smooth_area(const Field& phi, double h) {
  double a = 0;
  for (Eigen::Index k = 0; k < phi.size(); ++k) {
    const double p = step01(phi[k]);
    a += p * p * (3.0 - 2.0 * p);
  }
  return a * h * h;
}

namespace {

class AreaTerm final : public EnergyTerm {
 public:
  explicit AreaTerm(const SimConfig& c) : ar_(c.Ar) {}
  std::string name() const override { return "area"; }
  void add_explicit_mu(const CellView& c, Field& mu) const override {
    const double a0 = c.cell.area0;
    if (!(a0 > 0)) return;
    const Field& phi = c.cell.patch.phi;
    const double k = (smooth_area(phi, c.grid.h) - a0) / (ar_ * a0);
    for (Eigen::Index q = 0; q < phi.size(); ++q) {
      const double p = step01(phi[q]);
      mu[q] += k * 3.0 * p * (1.0 - p);  // d s / d phi = 6 p (1 - p) dp/dphi, dp/dphi = 1/2
    }
  }
  // At point x: k d s'/d phi + (d k / d phi(x)) s'(phi(x)), with
  // k = (A - A0)/(Ar A0), s' = 3 p (1 - p) and d A / d phi(x) = h^2 s'(phi(x)).
  void add_local_jacobian(const CellView& c, Field& jac) const override {
    const double a0 = c.cell.area0;
    if (!(a0 > 0)) return;
    const Field& phi = c.cell.patch.phi;
    const double h2 = c.grid.h * c.grid.h;
    const double k = (smooth_area(phi, c.grid.h) - a0) / (ar_ * a0);
    for (Eigen::Index q = 0; q < phi.size(); ++q) {
      const double raw = 0.5 * (1.0 + phi[q]);
      const double p = std::clamp(raw, 0.0, 1.0);
      const double ds = 3.0 * p * (1.0 - p);
      const double dds = (raw > 0.0 && raw < 1.0) ? 1.5 * (1.0 - 2.0 * p) : 0.0;
      jac[q] += k * dds + h2 * ds * ds / (ar_ * a0);
    }
  }
  // d mu(x) / d phi(y) = h^2 s'(x) s'(y) / (Ar A0) besides the local part.
  bool rank_one_jacobian(const CellView& c, Field& g, double& coef) const override {
    const double a0 = c.cell.area0;
    if (!(a0 > 0)) return false;
    const Field& phi = c.cell.patch.phi;
    g.resize(phi.size());
    for (Eigen::Index q = 0; q < phi.size(); ++q) {
      const double p = step01(phi[q]);
      g[q] = 3.0 * p * (1.0 - p);
    }
    coef = c.grid.h * c.grid.h / (ar_ * a0);
    return true;
  }
  double energy(const CellView& c) const override {
    const double a0 = c.cell.area0;
    if (!(a0 > 0)) return 0.0;
    const double d = smooth_area(c.cell.patch.phi, c.grid.h) - a0;
    return d * d / (2.0 * ar_ * a0);
  }

 private:
  double ar_;
};

}  // namespace

std::unique_ptr<EnergyTerm> make_area_term(const SimConfig& cfg) { return std::make_unique<AreaTerm>(cfg); }

}  // namespace cellfield::solver
