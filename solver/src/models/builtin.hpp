#pragma once
// The built-in activity models, one file each (solver/src/models/<name>.cpp).
// Each exposes its registry entry; models.cpp lists them in model_registry().
// The polar and nematic models also expose the variation of their energy with
// respect to their own fields, for the finite-difference tests.
#include <array>
#include <map>
#include <memory>
#include <string>

#include "cellfield/solver/models.hpp"
#include "cellfield/solver/patch_solver.hpp"
#include "../spectral_solver.hpp"
#include "stencils.hpp"

namespace cellfield::solver::models {

ModelEntry random_entry();
ModelEntry elongation_entry();
ModelEntry polar_entry();
ModelEntry nematic_entry();

// A model with its own patch fields and an energy of them (polar: Px, Py;
// nematic: q1, q2). `variation` gives dF/d(field k) per unit area on the
// cell's patch, field by field (the finite-difference tests check it).
class FieldModel : public ActivityModel {
 public:
  virtual std::vector<Field> variation(const CellView& c) const = 0;
};

// The set-up the polar and nematic models share: two fields per cell, started
// from `<prefix>.init` and `<prefix>.init_magnitude`, relaxed with the
// Laplacian implicit (one FFT solve of (1 + (tau/K) k^2) f = rhs per field,
// K = the elastic parameter Pa or Ne) and the rest explicit. The per-cell
// scalars are the phi-weighted means of the two fields.
class TwoFieldModel : public FieldModel {
 public:
  // Declares <prefix>.init ("direction" | "noise") and <prefix>.init_magnitude,
  // the initial values read by the constructor; `direction` says what the
  // "direction" mode makes of the cell's theta, `what` names the field(s).
  static void declare_init(io::ParamRegistry& r, const std::string& prefix, const std::string& what,
                           const std::string& direction);
  std::vector<double> scalar_values(const CellView& c) const override;
  void init_cell(int i, CellState& cell, const ModelContext& ctx) const override;
  void implicit_fields(const CellView& c, const std::vector<Field>& base, double te,
                       std::vector<Field>& out) const override;
  void finish_step(int i, CellState& cell, const CellView& c, const ModelContext& ctx) const override;
  void prepare_patch_size(int L) override;
  // The explicit part of d_t f_k (everything but the (1/elastic) Lap f_k term)
  // at the cell's current state, into r0 and r1.
  virtual void explicit_rate(const CellView& c, Field& r0, Field& r1) const = 0;

 protected:
  // angle_factor: the initial direction is (cos, sin)(angle_factor theta_i).
  TwoFieldModel(const io::Params& p, const SimConfig& cfg, const std::string& prefix, double elastic,
                double angle_factor);
  // Solves for the new fields from the explicit right-hand sides (overwritten)
  // and swaps them into cell.fields; returns the weighted means of the new fields.
  std::array<double, 2> implicit_update(CellState& cell, const ModelContext& ctx, Field& rhs0, Field& rhs1) const;
  std::vector<Field>& scratch() const { return scratch_.get(); }

  const double tau_;  // the step the solver was built for

 private:
  std::string init_;
  double init_m_, angle_factor_;
  std::unique_ptr<PatchSolver> solver_;  // the stabilized scheme's solve (numerics.patch_size, numerics.tau)
  // The implicit scheme's solves (any step), by patch size (prepare_patch_size).
  std::map<int, std::unique_ptr<SpectralSolver>> spectral_;
  double elastic_;
  double h_;  // the grid spacing
  stencil::Scratch scratch_;
};

}  // namespace cellfield::solver::models
