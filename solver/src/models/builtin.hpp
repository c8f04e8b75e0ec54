#pragma once
// The built-in activity models, one file each (solver/src/models/<name>.cpp).
// Each exposes its registry entry; models.cpp lists them in model_registry().
// The polar and nematic models also expose the variation of their energy with
// respect to their own fields, for the finite-difference tests.
#include "cellfield/solver/models.hpp"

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

// Initial values of a two-component field on a cell (polar P; nematic (q1, q2)):
// "direction": m (cos a, sin a) weight(phi) with a = k theta_i, theta_i the
// cell's direction (init.file column theta, else uniform from the cell's stream);
// "noise": m (N(0,1), N(0,1)) weight(phi) per grid point, seeded per cell and point.
void init_two_fields(int i, CellState& cell, const ModelContext& ctx, const std::string& mode, double m,
                     double angle_factor);

}  // namespace cellfield::solver::models
