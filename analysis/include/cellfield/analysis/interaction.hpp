#pragma once
// The cell-cell interaction of the multiphase-field model, measured on the
// phase fields of a frame (docs/analysis.md, "Neighbours as the model defines
// them"). B and w are the functions of the interaction energy of docs/models.md,
// computed here from their formulas (the analysis never includes the solver):
//
//   B(p) = 3/(sqrt(2) eps) (p^2 - 1)^2 / 4   (integrates to 1 across an equilibrium interface)
//   w(p) = exp(-2 artanh(p)^2)                (1 on the boundary, 0 far away; |p| clamped to 1 - 1e-12)
#include <vector>

#include "cellfield/io/frame.hpp"

namespace cellfield::analysis {

double interaction_B(double phi, double eps);
double interaction_w(double phi);

// Interaction per unit length of a flat contact between two equilibrium
// profiles tanh(n / (sqrt 2 eps)) whose zero level sets are `gap_over_eps * eps`
// apart (negative: overlapping): the integral across the contact of
// B(phi_i) w(phi_j). Dimensionless and independent of eps at fixed gap/eps;
// symmetric in the gap; 0.67433 for touching interfaces (gap 0).
double flat_contact_interaction(double gap_over_eps);

// The gap, in units of eps, at which a flat contact's interaction per unit
// length falls to `fraction` (0 < fraction < 1) of that of a touching one.
double interaction_range(double fraction);

// One pair of cells whose patches overlap.
struct PairInteraction {
  int a = 0, b = 0;  // cell indices in frame order, a < b
  double value = 0;  // (h^2/2) sum [B(phi_a) w(phi_b) + B(phi_b) w(phi_a)], length units
};

// Every pair of cells whose patches share a grid point (minimum image on
// periodic grids), in (a, b) order, with its interaction integral: the pair's
// share of the interaction energy F_INT times In. Deterministic (each pair is
// summed in a fixed order) whatever the thread count.
std::vector<PairInteraction> pair_interactions(const io::Frame& frame, double eps);

}  // namespace cellfield::analysis
