#pragma once
// The confinement: its signed distance on the grid and its energy term.
#include <memory>
#include <vector>

#include "cellfield/solver/config.hpp"
#include "cellfield/solver/terms.hpp"

namespace cellfield::solver {

// Signed distance to the wall on the grid (row-major nx * ny, negative inside,
// length units); empty when cfg has no confinement. Circle: ||x - c||_2 - R;
// square: ||x - c||_max - R (coordinates of the box, not wrapped); mask: exact
// Euclidean distance transform of the image resampled to the grid (the
// pixel containing each grid point, the image stretched over the box; image
// row = grid row y), measured between point centres and shifted
// by h/2 so that the wall lies half-way between an inside and an outside point.
std::vector<double> confinement_distance(const SimConfig& cfg);

// F_CO = (1/Co) sum_i int B(phi_i) w(phi_delta), phi_delta = tanh(d / (sqrt 2 eps)).
std::unique_ptr<EnergyTerm> make_confinement_term(const SimConfig& cfg);

}  // namespace cellfield::solver
