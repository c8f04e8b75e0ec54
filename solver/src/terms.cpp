#include "cellfield/solver/terms.hpp"

#include <cmath>

#include "cellfield/io/error.hpp"

#include "terms/area.hpp"
#include "terms/confinement.hpp"

namespace cellfield::solver {

namespace {

// The row loop the 5-point stencils share: out(k, s) for every point k of the
// periodic L x L patch, s = the neighbours' sum minus 4 f[k] (the edge points
// wrap around).
template <class Out>
void stencil_rows(const double* f, int L, Out&& out) {
  for (int row = 0; row < L; ++row) {
    const double* r = f + row * L;
    const double* up = f + ((row + 1) % L) * L;
    const double* dn = f + ((row + L - 1) % L) * L;
    const int k0 = row * L;
    out(k0, r[1] + r[L - 1] + up[0] + dn[0] - 4 * r[0]);
#pragma omp simd
    for (int q = 1; q < L - 1; ++q) out(k0 + q, r[q + 1] + r[q - 1] + up[q] + dn[q] - 4 * r[q]);
    out(k0 + L - 1, r[0] + r[L - 2] + up[L - 1] + dn[L - 1] - 4 * r[L - 1]);
  }
}

}  // namespace

void laplacian(const Field& f, int L, double h, Field& out) {
  out.resize(L * L);
  const double ih2 = 1.0 / (h * h);
  double* o = out.data();
  stencil_rows(f.data(), L, [&](int k, double s) { o[k] = s * ih2; });
}

void add_scaled_laplacian(const double* base, const double* g, int L, double c, double* out) {
  stencil_rows(g, L, [&](int k, double s) { out[k] = base[k] + c * s; });
}

void axpby_laplacian(const double* x, double a, const double* y, double b, const double* f, double c, int L, double h,
                     double* out) {
  const double k = c / (h * h);
  stencil_rows(f, L, [&](int q, double s) { out[q] = a * x[q] + b * y[q] + k * s; });
}

namespace {

// F_CH = (1/Ca) sum_cells int eps/2 |grad phi|^2 + W(phi)/eps, W = (phi^2-1)^2/4.
// Discretised with forward differences on the periodic patch, whose exact
// variation is -eps * (5-point Laplacian) + W'/eps. The stepper treats the
// Laplacian part and the linear part 2 phi/(eps Ca) of W'/(eps Ca) implicitly;
// the explicit rest (phi^3 - 3 phi)/(eps Ca) is concave on |phi| <= 1 (a convex-
// concave splitting of the double well), so it needs no stabilisation.
class CahnHilliard final : public EnergyTerm {
 public:
  explicit CahnHilliard(const SimConfig& c) : eps_(c.eps), ca_(c.Ca) {}
  std::string name() const override { return "cahn_hilliard"; }
  double implicit_kappa() const override { return eps_ / ca_; }
  double implicit_linear() const override { return 2.0 / (eps_ * ca_); }
  void add_explicit_mu(const CellView& c, Field& mu) const override {
    const Field& p = c.cell.patch.phi;
    mu += (p * p * p - 3.0 * p) * (1.0 / (eps_ * ca_));
  }
  // W''(phi)/(eps Ca) = (3 phi^2 - 1)/(eps Ca): explicit part and implicit 2/(eps Ca).
  void add_local_jacobian(const CellView& c, Field& jac) const override {
    const Field& phi = c.cell.patch.phi;
    jac += (3.0 * phi.square() - 1.0) * (1.0 / (eps_ * ca_));
  }
  double energy(const CellView& c) const override {
    const Field& p = c.cell.patch.phi;
    const int L = c.cell.patch.size();
    const double h = c.grid.h;
    double grad = 0.0;
    for (int b = 0; b < L; ++b) {
      const int bp = (b + 1) % L;
      for (int a = 0; a < L; ++a) {
        const double v = p[b * L + a];
        const double dx = p[b * L + (a + 1) % L] - v, dy = p[bp * L + a] - v;
        grad += dx * dx + dy * dy;
      }
    }
    const double well = ((p * p - 1.0).square()).sum() / 4.0;
    return (1.0 / ca_) * (0.5 * eps_ * grad + h * h * well / eps_);
  }

 private:
  double eps_, ca_;
};

// F_INT = (1/In) sum_i int B(phi_i) sum_{j != i} w(phi_j).
// mu_k gets (1/In) (B'(phi_k) sum_{j!=k} w_j + w'(phi_k) sum_{j!=k} B_j); the
// "local" form keeps only the first part (then not a gradient flow).
class Interaction final : public EnergyTerm {
 public:
  explicit Interaction(const SimConfig& c)
      : in_(c.In), full_(c.interaction == InteractionForm::Full), cb_(3.0 / (c.eps * std::sqrt(2.0))) {}
  std::string name() const override { return "interaction"; }
  void add_explicit_mu(const CellView& c, Field& mu) const override {
    const auto& w = c.work;
    if (full_) {
      mu += interaction_mu(w, in_);
    } else {
      mu += w.dB * w.others_w * (1.0 / in_);
    }
  }
  // (1/In) (B''(phi) sum w_j + w''(phi) sum B_j), B'' = cB (3 phi^2 - 1); the
  // second part needs w'' (work.d2w, computed for the linearized scheme).
  void add_local_jacobian(const CellView& c, Field& jac) const override {
    const Field& phi = c.cell.patch.phi;
    const double iin = 1.0 / in_;
    jac += iin * cb_ * (3.0 * phi.square() - 1.0) * c.work.others_w;
    if (full_) {
      if (c.work.d2w.size() != phi.size())
        throw Error("internal: the interaction's Jacobian needs w'' (linearized scheme)", ExitCode::internal);
      jac += iin * c.work.d2w * c.work.others_B;
    }
  }
  double energy(const CellView& c) const override {
    return (1.0 / in_) * c.grid.h * c.grid.h * (c.work.B * c.work.others_w).sum();
  }

 private:
  double in_;
  bool full_;
  double cb_;
};

}  // namespace

const std::vector<TermEntry>& term_registry() {
  static const std::vector<TermEntry> reg = {
      {"cahn_hilliard", "F_CH: each cell's interface (double well and gradient), weighted by 1/Ca",
       [](io::ParamRegistry& r) {
         r.real("physics.Ca", 0.018, 1e-8, 1e8, "1", "capillary number (weights F_CH by 1/Ca)");
       },
       [](const io::Params&, const SimConfig& c) -> std::unique_ptr<EnergyTerm> {
         return std::make_unique<CahnHilliard>(c);
       }},
      {"interaction", "F_INT: the repulsion of overlapping cells, weighted by 1/In",
       [](io::ParamRegistry& r) {
         r.real("physics.In", 0.025, 1e-8, 1e8, "1", "interaction number (weights F_INT by 1/In)")
             .text("numerics.interaction", "full", {"full", "local"},
                   "full: exact variation of F_INT (both terms); local: drop the w'(phi_i) sum B term");
       },
       [](const io::Params&, const SimConfig& c) -> std::unique_ptr<EnergyTerm> {
         return std::make_unique<Interaction>(c);
       }},
      {"confinement", "F_CO: the repulsion of a fixed wall, weighted by 1/Co (domain.confinement)",
       [](io::ParamRegistry& r) {
         r.text("domain.confinement", "none", {"none", "circle", "square", "mask"},
                "wall around the cells (energy F_CO): circle (2-norm), square (max-norm) or a mask image")
             .real("confinement.center_x", -1.0, -1.0, 1e6, "length", "wall centre x (-1 = box centre)")
             .when("domain.confinement", {"circle", "square"})
             .real("confinement.center_y", -1.0, -1.0, 1e6, "length", "wall centre y (-1 = box centre)")
             .when("domain.confinement", {"circle", "square"})
             .real("confinement.radius", 0.0, 0.0, 1e6, "length",
                   "circle radius or square half side (0 = half the shorter box side)")
             .when("domain.confinement", {"circle", "square"})
             .text("confinement.mask", "", {}, "mask image (TIFF/PNG, inside = nonzero) stretched over the box")
             .when("domain.confinement", {"mask"})
             .real("physics.Co", 0.004, 1e-8, 1e8, "1", "confinement number (weights F_CO by 1/Co)");
         r.applies_when("physics.Co", "domain.confinement", {"circle", "square", "mask"});
       },
       [](const io::Params&, const SimConfig& c) -> std::unique_ptr<EnergyTerm> {
         return c.confinement.kind != ConfinementKind::None ? make_confinement_term(c) : nullptr;
       }},
      {"area", "F_A: each cell's area held near its start, weighted by 1/Ar (0 = off)",
       [](io::ParamRegistry& r) {
         r.real("physics.Ar", 1e-4, 0.0, 1e8, "1",
                "area constraint number: F_A = (1/Ar) sum_i (A_i - A_i0)^2 / (2 A_i0) keeps each cell's area near "
                "its start (0 = none, the conserved model as written, whose cells lose area into their far field; "
                "docs/models.md, \"Area\")");
       },
       [](const io::Params&, const SimConfig& c) -> std::unique_ptr<EnergyTerm> {
         return c.Ar > 0 ? make_area_term(c) : nullptr;
       }},
  };
  return reg;
}

TermList make_terms(const io::Params& params, const SimConfig& cfg) {
  TermList t;
  for (const auto& e : term_registry())
    if (auto term = e.make(params, cfg)) t.push_back(std::move(term));
  return t;
}

}  // namespace cellfield::solver
