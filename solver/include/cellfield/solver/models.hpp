#pragma once
// Activity models: the definition of each cell's velocity v_i and the
// evolution of whatever state the model keeps. Registered by name.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/params.hpp"
#include "cellfield/solver/cell_state.hpp"
#include "cellfield/solver/config.hpp"
#include "cellfield/solver/terms.hpp"

namespace cellfield::solver {

struct ModelContext {
  const io::Grid& grid;
  double tau;
  long step;  // index of the step being taken (the RNG counter)
  std::uint64_t seed;
  double t = 0.0;  // time at the start of the step
};

class ActivityModel {
 public:
  virtual ~ActivityModel() = default;
  virtual std::string name() const = 0;
  // Names of the per-cell patch fields the model keeps (stored in CellState::fields).
  virtual std::vector<std::string> field_names() const { return {}; }
  // Per-cell numbers written with every frame (e.g. a shape tensor's S11, S12).
  virtual std::vector<std::string> scalar_names() const { return {}; }
  virtual std::vector<double> scalar_values(const CellView& c) const { return {}; }
  // Global sum fields the model needs (e.g. S = sum_j S_j phit_j): how many,
  // and this cell's contributions on its patch. The stepper assembles them from
  // phi^n before the advection and hands each cell the totals (own included) on
  // its patch in work.model_sum.
  virtual int n_sum_channels() const { return 0; }
  virtual void sum_contributions(int i, const CellView& c, std::vector<Field>& out) const {}
  // Sets the model's initial state of cell i.
  virtual void init_cell(int i, CellState& cell, const ModelContext& ctx) const = 0;
  // Fills work.v (uniform) or work.vx/vy (field) with v_i, before v0.
  virtual void velocity(int i, const CellView& c, CellWork& work) const = 0;
  // Adds the model's contribution to mu_i (default: none).
  virtual void add_mu(const CellView& c, Field& mu) const {}
  // Name under which the model's own energy is reported ("" = it has none).
  virtual std::string energy_name() const { return ""; }
  // Energy of the model's own terms for this cell (default: none).
  virtual double energy(const CellView& c) const { return 0.0; }
  // Advances the model's state of cell i by one step (stabilized and linearized schemes).
  virtual void advance(int i, CellState& cell, const CellView& c, const ModelContext& ctx) const = 0;

  // The implicit scheme (docs/numerics.md, "The implicit step"). One fixed-point
  // iteration of the model's fields: with c holding the current iterate of phi
  // and of the fields, `base` the combination of the fields' history that the
  // time formula needs and `te` its effective step, writes the next iterate of
  // field k, the solution of (1 + (te/elastic) K) f_k = base_k + te rest_k(iterate),
  // into out[k]. Models without fields do nothing.
  virtual void implicit_fields(const CellView& c, const std::vector<Field>& base, double te,
                               std::vector<Field>& out) const {}
  // After a step of the implicit scheme was accepted (phi and the fields hold
  // the new state; ctx.tau is the step taken): the model's per-cell numbers,
  // e.g. the random model's noise on theta.
  virtual void finish_step(int i, CellState& cell, const CellView& c, const ModelContext& ctx) const = 0;
  // Makes whatever the model solves on a patch ready for patches of side L
  // (numerics.patch_growth = "cell": cells' patches differ in size). Called
  // outside parallel regions, before any cell of that size is stepped.
  virtual void prepare_patch_size(int L) {}
};

struct ModelEntry {
  std::string name;
  std::string doc;
  std::function<void(io::ParamRegistry&)> declare;  // the model's own parameters
  std::function<std::unique_ptr<ActivityModel>(const io::Params&, const SimConfig&)> make;
};

// Every registered model (the one place that lists them).
const std::vector<ModelEntry>& model_registry();
std::unique_ptr<ActivityModel> make_model(const io::Params& p, const SimConfig& cfg);

}  // namespace cellfield::solver
