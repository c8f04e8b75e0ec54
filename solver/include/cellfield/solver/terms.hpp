#pragma once
// Energy terms. Each adds its part of the chemical potential mu_i = dF/dphi_i
// (per unit area) on a cell's patch and reports its share of the energy. A term
// with a linear fourth-order part (Cahn-Hilliard) reports its coefficient so
// that the stepper treats -kappa Laplace(phi) implicitly.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/params.hpp"
#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/cell_state.hpp"
#include "cellfield/solver/config.hpp"

namespace cellfield::solver {

struct CellView {
  const CellState& cell;
  const CellWork& work;
  const io::Grid& grid;
};

class EnergyTerm {
 public:
  virtual ~EnergyTerm() = default;
  virtual std::string name() const = 0;
  // Adds the explicitly treated part of mu_i.
  virtual void add_explicit_mu(const CellView& c, Field& mu) const = 0;
  // kappa of an implicit -kappa * Laplace(phi) part of mu_i (0: none).
  virtual double implicit_kappa() const { return 0.0; }
  // c of an implicit linear part c * phi of mu_i (0: none).
  virtual double implicit_linear() const { return 0.0; }
  // Adds the local Jacobian of the term's whole mu_i (explicit and implicit
  // linear parts, not the -kappa Laplace(phi) part): d mu_i(x) / d phi_i(x) at
  // each point x, the other cells held fixed. The linearized scheme's operator
  // is built from the sum over the terms (docs/numerics.md). Default: none.
  virtual void add_local_jacobian(const CellView& c, Field& jac) const {}
  // A term whose mu_i(x) depends on phi_i everywhere through one integral (the
  // area constraint) has the rank-one Jacobian c g(x) g(y): it sets g and c and
  // returns true (the implicit scheme's multigrid map inverts it exactly,
  // docs/numerics.md). Default: none.
  virtual bool rank_one_jacobian(const CellView& c, Field& g, double& coef) const { return false; }
  // This cell's share of the term's energy (the total is the sum over cells).
  virtual double energy(const CellView& c) const = 0;
  // Adds what the term contributes to the trajectory layout (e.g. a wall mask).
  virtual void describe(io::TrajectoryLayout& layout) const {}
};

using TermList = std::vector<std::unique_ptr<EnergyTerm>>;

// An energy term as registered: its name, what it is, the parameters it
// declares (each declared here only), and the term a configuration asks for
// (nullptr when the configuration does not use it).
struct TermEntry {
  std::string name;
  std::string doc;
  std::function<void(io::ParamRegistry&)> declare;
  std::function<std::unique_ptr<EnergyTerm>(const io::Params&, const SimConfig&)> make;
};

// Every registered energy term, in output order (the one place that lists them).
const std::vector<TermEntry>& term_registry();

// The energy terms a configuration asks for (Cahn-Hilliard and interaction
// always; the confinement and the area constraint when configured).
TermList make_terms(const io::Params& params, const SimConfig& cfg);

// The interaction's chemical potential in its full form on a cell's patch,
// (1/In) (B'(phi) sum_{j!=i} w_j + w'(phi) sum_{j!=i} B_j), from the cell's work
// arrays (an expression over them: use it while they live).
inline auto interaction_mu(const CellWork& w, double In) {
  return (w.dB * w.others_w + w.dw * w.others_B) * (1.0 / In);
}

// Discrete 5-point Laplacian on a periodic L x L patch (spacing h).
void laplacian(const Field& f, int L, double h, Field& out);
// out[k] = base[k] + c (the 5-point stencil sum of g at k), on a periodic L x L
// patch: the right-hand side base + c h^2 Lap5(g) of the FFT steps, written
// straight into their input buffer.
void add_scaled_laplacian(const double* base, const double* g, int L, double c, double* out);
// out = a x + b y + c Lap5(f) on a periodic L x L patch, in one pass.
void axpby_laplacian(const double* x, double a, const double* y, double b, const double* f, double c, int L, double h,
                     double* out);

}  // namespace cellfield::solver
