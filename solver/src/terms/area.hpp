#pragma once
// The area constraint (docs/models.md, "Area"): F_A = (1/Ar) sum_i (A_i - A_i0)^2 / (2 A_i0),
// A_i = int s(phi_i), s a smooth step (0 outside, 1 inside).
#include <memory>

#include "cellfield/solver/config.hpp"
#include "cellfield/solver/terms.hpp"

namespace cellfield::solver {

// Smooth area of a cell on its patch: h^2 sum s(phi), s = p^2 (3 - 2 p),
// p = (1 + phi)/2 clamped to [0, 1] (s = 1/2 at phi = 0).
double smooth_area(const Field& phi, double h);
std::unique_ptr<EnergyTerm> make_area_term(const SimConfig& cfg);

}  // namespace cellfield::solver
