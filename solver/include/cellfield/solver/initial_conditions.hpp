#pragma once
// Initial cell positions and radii, and the tanh profile that turns them into
// phase fields on patches.
#include <array>
#include <cmath>
#include <vector>

#include "cellfield/solver/cell_state.hpp"
#include "cellfield/solver/config.hpp"

namespace cellfield::solver {

struct Disc {
  double x, y, r;
  double theta = std::nan("");  // initial direction (random model), NaN = drawn
};

// Positions for cfg.init (lattice, random sequential placement or CSV file).
// Throws cellfield::Error when the cells cannot be placed.
std::vector<Disc> initial_discs(const SimConfig& cfg);

// A cell of radius r at (x, y): phi = tanh((r - |x - c|) / (sqrt(2) eps)) on a
// patch centred on the disc.
CellState make_disc_cell(const Disc& d, const SimConfig& cfg);

}  // namespace cellfield::solver
