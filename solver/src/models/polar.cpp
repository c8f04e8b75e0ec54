// Polar model (Wenzel et al. 2019): a polarisation field P_i on each cell's
// patch with the Frank-Oseen type energy
//
//   F_P = (1/Pa) sum_i int |grad P_i|^2/2 + (c_p/4)|P_i|^2 (|P_i|^2 - 2 phi_i) + beta P_i . grad phi_i,
//
// relaxational dynamics d_t P_i = -dF/dP_i (no self-advection) and the active
// velocity v_i = P_i(x), which varies over the cell. Discretisation: forward
// differences in |grad P|^2 (variation -Lap5 P), central differences in
// grad phi (variation wrt phi: -div P, central). Time step: the Laplacian is
// implicit (FFT solve of (1 + tau/Pa K) P^{n+1} = rhs), the rest explicit.
#include <fmt/format.h>

#include <cmath>

#include "builtin.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/solver/patch_solver.hpp"
#include "stencils.hpp"

namespace cellfield::solver::models {

namespace {

class PolarModel final : public TwoFieldModel {
 public:
  PolarModel(const io::Params& p, const SimConfig& cfg)
      : TwoFieldModel(p, cfg, "polar", p.real("polar.Pa"), 1.0),
        pa_(p.real("polar.Pa")),
        cp_(p.real("polar.c_p")),
        beta_(p.real("polar.beta")) {}

  std::string name() const override { return "polar"; }
  std::vector<std::string> field_names() const override { return {"Px", "Py"}; }
  std::vector<std::string> scalar_names() const override { return {"P_mean_x", "P_mean_y"}; }
  std::string energy_name() const override { return "frank_oseen"; }

  void velocity(int, const CellView& c, CellWork& work) const override {
    work.uniform_velocity = false;
    work.vx = c.cell.fields[0];
    work.vy = c.cell.fields[1];
    // The cell's polarity: the weighted mean of P over the cell.
    work.v = stencil::weighted_mean(c.cell.patch.phi, work.vx, work.vy);
  }

  void add_mu(const CellView& c, Field& mu) const override {
    const Field &px = c.cell.fields[0], &py = c.cell.fields[1];
    auto& s = scratch();
    const double h = c.grid.h;
    stencil::dx(px, c.cell.patch.size(), h, s[0]);
    stencil::dy(py, c.cell.patch.size(), h, s[1]);
    mu += (1.0 / pa_) * (-0.5 * cp_ * (px.square() + py.square()) - beta_ * (s[0] + s[1]));
  }

  double energy(const CellView& c) const override {
    const Field &px = c.cell.fields[0], &py = c.cell.fields[1], &phi = c.cell.patch.phi;
    auto& s = scratch();
    const double h = c.grid.h;
    stencil::dx(phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(phi, c.cell.patch.size(), h, s[1]);
    const double grad =
        0.5 * (stencil::forward_grad_sq(px, c.cell.patch.size()) + stencil::forward_grad_sq(py, c.cell.patch.size()));
    const Field p2 = px.square() + py.square();
    const double bulk = ((0.25 * cp_) * p2 * (p2 - 2.0 * phi) + beta_ * (px * s[0] + py * s[1])).sum();
    return (1.0 / pa_) * (grad + h * h * bulk);
  }

  std::vector<Field> variation(const CellView& c) const override {
    const Field &px = c.cell.fields[0], &py = c.cell.fields[1], &phi = c.cell.patch.phi;
    const double h = c.grid.h;
    Field gx, gy, lx, ly;
    stencil::dx(phi, c.cell.patch.size(), h, gx);
    stencil::dy(phi, c.cell.patch.size(), h, gy);
    laplacian(px, c.cell.patch.size(), h, lx);
    laplacian(py, c.cell.patch.size(), h, ly);
    const Field r = cp_ * (px.square() + py.square() - phi);
    return {(1.0 / pa_) * (-lx + r * px + beta_ * gx), (1.0 / pa_) * (-ly + r * py + beta_ * gy)};
  }

  void explicit_rate(const CellView& c, Field& r0, Field& r1) const override {
    // d_t P = (1/Pa) Lap P - (1/Pa) (c_p (|P|^2 - phi) P + beta grad phi): the part after the Laplacian.
    const Field& phi = c.cell.patch.phi;
    const Field &px = c.cell.fields[0], &py = c.cell.fields[1];
    auto& s = scratch();
    const double h = c.grid.h, k = 1.0 / pa_;
    stencil::dx(phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(phi, c.cell.patch.size(), h, s[1]);
    s[2] = cp_ * (px.square() + py.square() - phi);
    r0 = -k * (s[2] * px + beta_ * s[0]);
    r1 = -k * (s[2] * py + beta_ * s[1]);
  }

  void advance(int, CellState& cell, const CellView& c, const ModelContext& ctx) const override {
    // (1 + tau/Pa K) P^{n+1} = P^n - (tau/Pa) (c_p (|P|^2 - phi) P + beta grad phi), phi = phi*
    // (the advected phase field of this step).
    const Field& phi = c.cell.patch.phi;
    const Field &px = cell.fields[0], &py = cell.fields[1];
    auto& s = scratch();
    const double h = c.grid.h, k = tau_ / pa_;
    stencil::dx(phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(phi, c.cell.patch.size(), h, s[1]);
    s[2] = cp_ * (px.square() + py.square() - phi);
    s[3] = px - k * (s[2] * px + beta_ * s[0]);
    s[0] = py - k * (s[2] * py + beta_ * s[1]);
    const auto m = implicit_update(cell, ctx, s[3], s[0]);
    cell.theta = std::atan2(m[1], m[0]);
  }

 private:
  double pa_, cp_, beta_;
};

}  // namespace

ModelEntry polar_entry() {
  return {"polar", "polarisation field per cell with a Frank-Oseen energy, v_i = P_i(x) (Wenzel et al. 2019)",
          [](io::ParamRegistry& r) {
            r.real("polar.Pa", 1.0, 1e-8, 1e8, "1", "elastic parameter Pa (weights F_P by 1/Pa)")
                .real("polar.c_p", 1.0, 0.0, 1e8, "1", "c_p: |P| = 1 inside (phi = 1), P = 0 outside")
                .real("polar.beta", 0.01, -1e8, 1e8, "1/length",
                      "beta: anchoring of P to grad phi at the boundary (beta > 0: P points outward)");
            TwoFieldModel::declare_init(r, "polar", "P", "uniform along the cell's theta");
          },
          [](const io::Params& p, const SimConfig& cfg) -> std::unique_ptr<ActivityModel> {
            return std::make_unique<PolarModel>(p, cfg);
          }};
}

}  // namespace cellfield::solver::models
