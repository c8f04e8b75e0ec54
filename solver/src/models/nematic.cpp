// Nematic model: a Q-tensor Q_i = [[q1, q2], [q2, -q1]] on each cell's patch
// with the Landau-de Gennes type energy
//
//   F_Q = (1/Ne) sum_i int |grad Q_i|^2/2 + tr Q_i^2 (-(c_n/2) phi_i + (c_n/4) tr Q_i^2)
//                          + gamma grad phi_i . Q_i grad phi_i,
//
// |grad Q|^2 = 2 (|grad q1|^2 + |grad q2|^2), tr Q^2 = 2 (q1^2 + q2^2).
// Convention (docs/models.md, nematic): d_t Q = -dF/dQ taken as the symmetric traceless
// derivative, i.e. d_t q_k = -(1/2) dF/dq_k. The active velocity is
// v_i = div Q_i = (d_x q1 + d_y q2, d_x q2 - d_y q1) (central differences).
// Time step as for the polar model: implicit Laplacian, explicit rest.
#include <cmath>

#include "builtin.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/solver/patch_solver.hpp"
#include "stencils.hpp"

namespace cellfield::solver::models {

namespace {

class NematicModel final : public TwoFieldModel {
 public:
  NematicModel(const io::Params& p, const SimConfig& cfg)
      : TwoFieldModel(p, cfg, "nematic", p.real("nematic.Ne"), 2.0),
        ne_(p.real("nematic.Ne")),
        cn_(p.real("nematic.c_n")),
        gamma_(p.real("nematic.gamma")) {}

  std::string name() const override { return "nematic"; }
  std::vector<std::string> field_names() const override { return {"q1", "q2"}; }
  std::vector<std::string> scalar_names() const override { return {"q1_mean", "q2_mean"}; }
  std::string energy_name() const override { return "landau_de_gennes"; }

  void velocity(int, const CellView& c, CellWork& work) const override {
    const Field &q1 = c.cell.fields[0], &q2 = c.cell.fields[1];
    auto& s = scratch();
    const double h = c.grid.h;
    work.uniform_velocity = false;
    stencil::dx(q1, c.cell.patch.size(), h, s[0]);
    stencil::dy(q2, c.cell.patch.size(), h, s[1]);
    work.vx = s[0] + s[1];
    stencil::dx(q2, c.cell.patch.size(), h, s[0]);
    stencil::dy(q1, c.cell.patch.size(), h, s[1]);
    work.vy = s[0] - s[1];
    work.v = stencil::weighted_mean(c.cell.patch.phi, work.vx, work.vy);
  }

  void add_mu(const CellView& c, Field& mu) const override {
    // (1/Ne) (-c_n (q1^2 + q2^2) - 2 gamma div(Q grad phi)), central differences.
    const Field &q1 = c.cell.fields[0], &q2 = c.cell.fields[1], &phi = c.cell.patch.phi;
    auto& s = scratch();
    const double h = c.grid.h;
    stencil::dx(phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(phi, c.cell.patch.size(), h, s[1]);
    s[2] = q1 * s[0] + q2 * s[1];  // (Q grad phi)_x
    s[3] = q2 * s[0] - q1 * s[1];  // (Q grad phi)_y
    stencil::dx(s[2], c.cell.patch.size(), h, s[0]);
    stencil::dy(s[3], c.cell.patch.size(), h, s[1]);
    mu += (1.0 / ne_) * (-cn_ * (q1.square() + q2.square()) - 2.0 * gamma_ * (s[0] + s[1]));
  }

  double energy(const CellView& c) const override {
    const Field &q1 = c.cell.fields[0], &q2 = c.cell.fields[1], &phi = c.cell.patch.phi;
    auto& s = scratch();
    const double h = c.grid.h;
    stencil::dx(phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(phi, c.cell.patch.size(), h, s[1]);
    const double grad =
        stencil::forward_grad_sq(q1, c.cell.patch.size()) + stencil::forward_grad_sq(q2, c.cell.patch.size());
    const Field q = q1.square() + q2.square();  // tr Q^2 = 2 q
    const double bulk =
        (cn_ * q * (q - phi) + gamma_ * (q1 * (s[0].square() - s[1].square()) + 2.0 * q2 * s[0] * s[1])).sum();
    return (1.0 / ne_) * (grad + h * h * bulk);
  }

  std::vector<Field> variation(const CellView& c) const override {
    // dF/dq_k (the plain derivative; the dynamics uses half of it).
    const Field &q1 = c.cell.fields[0], &q2 = c.cell.fields[1], &phi = c.cell.patch.phi;
    const double h = c.grid.h;
    Field gx, gy, l1, l2;
    stencil::dx(phi, c.cell.patch.size(), h, gx);
    stencil::dy(phi, c.cell.patch.size(), h, gy);
    laplacian(q1, c.cell.patch.size(), h, l1);
    laplacian(q2, c.cell.patch.size(), h, l2);
    const Field r = 4.0 * cn_ * (q1.square() + q2.square()) - 2.0 * cn_ * phi;
    return {(1.0 / ne_) * (-2.0 * l1 + r * q1 + gamma_ * (gx.square() - gy.square())),
            (1.0 / ne_) * (-2.0 * l2 + r * q2 + 2.0 * gamma_ * gx * gy)};
  }

  void explicit_rate(const CellView& c, Field& r0, Field& r1) const override {
    // d_t q_k = (1/Ne) Lap q_k + (1/Ne) (c_n (phi - 2 (q1^2 + q2^2)) q_k - anchoring): the part after the Laplacian.
    const Field& phi = c.cell.patch.phi;
    const Field &q1 = c.cell.fields[0], &q2 = c.cell.fields[1];
    auto& s = scratch();
    const double h = c.grid.h, k = 1.0 / ne_;
    stencil::dx(phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(phi, c.cell.patch.size(), h, s[1]);
    s[2] = cn_ * (phi - 2.0 * (q1.square() + q2.square()));
    r0 = k * (s[2] * q1 - 0.5 * gamma_ * (s[0].square() - s[1].square()));
    r1 = k * (s[2] * q2 - gamma_ * s[0] * s[1]);
  }

  void advance(int, CellState& cell, const CellView& c, const ModelContext& ctx) const override {
    // (1 + tau/Ne K) q^{n+1} = q^n + (tau/Ne) (c_n (phi - 2 (q1^2 + q2^2)) q - gamma-term), phi = phi*.
    const Field& phi = c.cell.patch.phi;
    const Field &q1 = cell.fields[0], &q2 = cell.fields[1];
    auto& s = scratch();
    const double h = c.grid.h, k = tau_ / ne_;
    stencil::dx(phi, c.cell.patch.size(), h, s[0]);
    stencil::dy(phi, c.cell.patch.size(), h, s[1]);
    s[2] = cn_ * (phi - 2.0 * (q1.square() + q2.square()));
    s[3] = q1 + k * (s[2] * q1 - 0.5 * gamma_ * (s[0].square() - s[1].square()));
    s[0] = q2 + k * (s[2] * q2 - gamma_ * s[0] * s[1]);
    const auto m = implicit_update(cell, ctx, s[3], s[0]);
    cell.theta = 0.5 * std::atan2(m[1], m[0]);  // director angle of the mean Q
  }

 private:
  double ne_, cn_, gamma_;
};

}  // namespace

ModelEntry nematic_entry() {
  return {"nematic", "Q-tensor per cell with a Landau-de Gennes energy, v_i = div Q_i(x)",
          [](io::ParamRegistry& r) {
            r.real("nematic.Ne", 1.0, 1e-8, 1e8, "1", "elastic parameter Ne (weights F_Q by 1/Ne)")
                .real("nematic.c_n", 1.0, 0.0, 1e8, "1", "c_n: tr Q^2 = phi inside, Q = 0 outside")
                .real("nematic.gamma", 0.1, -1e8, 1e8, "1",
                      "gamma: anchoring at the boundary (gamma > 0: director tangential)");
            TwoFieldModel::declare_init(r, "nematic", "(q1, q2)", "uniform director along the cell's theta");
          },
          [](const io::Params& p, const SimConfig& cfg) -> std::unique_ptr<ActivityModel> {
            return std::make_unique<NematicModel>(p, cfg);
          }};
}

}  // namespace cellfield::solver::models
