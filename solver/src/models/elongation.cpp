// Elongation model (Mueller et al. 2019): each cell's shape tensor
//
//   S_i = int [[ (phi_y^2 - phi_x^2)/2, -phi_x phi_y ], [ -phi_x phi_y, (phi_x^2 - phi_y^2)/2 ]] dx
//
// (traceless, symmetric; its positive eigenvalue's eigenvector is the long
// axis), the global field S = sum_j S_j phit_j assembled like the other sum
// fields (two channels, S11 and S12), and the velocity v_i = int phit_i div S dx,
// constant over the cell and not normalised. phit is stencil::weight(phi)
// (docs/models.md); derivatives are central differences. The cell's own term
// drops out of v_i exactly: sum phit D(phit) = 0 for the antisymmetric D.
// By default S_i is built from the gradients of phi; elongation.shape_field =
// "phit" builds it from phit = (1 + phi)/2 (a quarter of it). The default is
// phi, the field the paper writes S_i with; at the paper's activities neither
// gives its liquid (docs/models.md, "elongation": the scale and the runaway,
// measured).
#include <cmath>

#include "builtin.hpp"
#include "cellfield/solver/terms.hpp"
#include "stencils.hpp"

namespace cellfield::solver::models {

namespace {

class ElongationModel final : public ActivityModel {
 public:
  ElongationModel(const io::Params& p, const SimConfig& cfg)
      : scale_(p.text("elongation.shape_field") == "phit" ? 0.25 : 1.0),
        sign_(p.text("elongation.sign") == "minus" ? -1.0 : 1.0),
        mobility_(p.real("elongation.passive_mobility")),
        in_(cfg.In),
        v0_(cfg.v0),
        scratch_(3, cfg.patch) {}

  std::string name() const override { return "elongation"; }
  std::vector<std::string> scalar_names() const override { return {"S11", "S12"}; }
  std::vector<double> scalar_values(const CellView& c) const override {
    const auto s = shape(c);
    return {s[0], s[1]};
  }
  int n_sum_channels() const override { return 2; }
  void sum_contributions(int, const CellView& c, std::vector<Field>& out) const override {
    const auto s = shape(c);
    const Field& phi = c.cell.patch.phi;
    out[0].resize(phi.size());
    out[1].resize(phi.size());
    for (Eigen::Index k = 0; k < phi.size(); ++k) {
      const double w = stencil::weight(phi[k]);
      out[0][k] = s[0] * w;
      out[1][k] = s[1] * w;
    }
  }
  void init_cell(int, CellState& cell, const ModelContext&) const override {
    if (!std::isfinite(cell.theta)) cell.theta = 0.0;  // set to the long axis from the first step on
  }
  void velocity(int, const CellView& c, CellWork& work) const override {
    // v_i = h^2 sum phit_i (d_x S11 + d_y S12, d_x S12 - d_y S11) on the patch.
    auto& s = scratch_.get();
    const double h = c.grid.h;
    const Field& phi = c.cell.patch.phi;
    s[2].resize(phi.size());
    for (Eigen::Index k = 0; k < phi.size(); ++k) s[2][k] = stencil::weight(phi[k]);
    stencil::dx(work.model_sum[0], c.cell.patch.size(), h, s[0]);
    stencil::dy(work.model_sum[1], c.cell.patch.size(), h, s[1]);
    const double vx = (s[2] * (s[0] + s[1])).sum() * h * h;
    stencil::dx(work.model_sum[1], c.cell.patch.size(), h, s[0]);
    stencil::dy(work.model_sum[0], c.cell.patch.size(), h, s[1]);
    const double vy = (s[2] * (s[0] - s[1])).sum() * h * h;
    work.uniform_velocity = true;
    work.v = {sign_ * vx, sign_ * vy};
    if (mobility_ > 0 && v0_ != 0 && work.others_w.size() == phi.size() && work.dB.size() == phi.size()) {
      // elongation.passive_mobility m: the velocity gains m F_i, with F_i =
      // h^2 sum mu_int grad phi_i the force of the neighbours' repulsion on the
      // cell (minus the derivative of F_INT for a translation of the cell), as
      // the cited model's force balance has it. Divided by v0, which multiplies v.
      stencil::dx(phi, c.cell.patch.size(), h, s[0]);
      stencil::dy(phi, c.cell.patch.size(), h, s[1]);
      s[2] = interaction_mu(work, in_);
      const double fx = (s[2] * s[0]).sum() * h * h, fy = (s[2] * s[1]).sum() * h * h;
      work.v[0] += mobility_ * fx / v0_;
      work.v[1] += mobility_ * fy / v0_;
    }
  }
  void advance(int, CellState& cell, const CellView& c, const ModelContext&) const override {
    const auto s = shape(c);
    cell.theta = 0.5 * std::atan2(s[1], s[0]);  // long axis
  }
  void finish_step(int i, CellState& cell, const CellView& c, const ModelContext& ctx) const override {
    advance(i, cell, c, ctx);
  }

  // (S11, S12) of the cell on its patch (central differences), times 1/4 when
  // built from phit (its gradient is half phi's).
  std::array<double, 2> shape(const CellView& c) const {
    auto& s = scratch_.get();
    const double h = c.grid.h;
    stencil::dx(c.cell.patch.phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(c.cell.patch.phi, c.cell.patch.size(), h, s[1]);
    const double s11 = scale_ * 0.5 * (s[1].square() - s[0].square()).sum() * h * h;
    const double s12 = -scale_ * (s[0] * s[1]).sum() * h * h;
    return {s11, s12};
  }

 private:
  double scale_;
  double sign_;      // elongation.sign: +1 the paper's printed v_i, -1 the cited model's sign
  double mobility_;  // elongation.passive_mobility (0: the paper's model)
  double in_, v0_;
  stencil::Scratch scratch_;
};

}  // namespace

ModelEntry elongation_entry() {
  return {"elongation", "velocity along the cell's long axis from the interpolated shape tensor (Mueller et al. 2019)",
          [](io::ParamRegistry& r) {
            r.text("elongation.shape_field", "phi", {"phi", "phit"},
                   "field whose gradients build the shape tensor S_i: phi, or phit = (1 + phi)/2 (a quarter of the "
                   "tensor, so a quarter of the drive)");
            r.text("elongation.sign", "plus", {"plus", "minus"},
                   "sign of the drive: plus, v_i = int phit_i div S as the paper prints it; minus, v_i = -int phit_i "
                   "div S, the sign of the cited model's active force (-zeta with zeta > 0 extensile; docs/models.md)");
            r.real("elongation.passive_mobility", 0.0, 0.0, 1e6, "1",
                   "m: each cell's velocity gains m times the force of its neighbours' repulsion, int mu_int grad "
                   "phi_i (the cited model's force balance; 0, the default, is the paper's model; docs/models.md)");
          },
          [](const io::Params& p, const SimConfig& cfg) -> std::unique_ptr<ActivityModel> {
            return std::make_unique<ElongationModel>(p, cfg);
          }};
}

}  // namespace cellfield::solver::models
