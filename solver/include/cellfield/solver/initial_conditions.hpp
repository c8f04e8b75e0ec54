#pragma once
// Initial cell positions and radii, and the tanh profile that turns them into
// phase fields on patches.
#include <array>
#include <cmath>
#include <functional>
#include <vector>

#include "cellfield/solver/cell_state.hpp"
#include "cellfield/solver/config.hpp"

namespace cellfield::solver {

struct Disc {
  double x, y, r;
  double theta = std::nan("");  // initial direction (random model), NaN = drawn
};

// Positions for cfg.init (lattice, random sequential placement or CSV file).
// Throws cellfield::Error when the cells cannot be placed. With clipped cells
// and init.packing_target = covered (periodic box, radius from init.packing)
// their common radius is covering_radius's.
std::vector<Disc> initial_discs(const SimConfig& cfg);

// The radius at which the discs, each cut back to its Voronoi cell less
// init.gap/2 (and, in a confinement, at the wall less 4 eps), cover `target`
// of the periodic box (of the confinement's inside) on the grid; the largest
// useful radius plus h when the target is beyond what the cut cells can cover.
double covering_radius(const std::vector<Disc>& discs, const SimConfig& cfg, double target);

// A cell of radius r at (x, y): phi = tanh((r - |x - c|) / (sqrt(2) eps)) on a
// patch centred on the disc.
CellState make_disc_cell(const Disc& d, const SimConfig& cfg);

// The cells of cfg's initial condition. With cfg.clip_discs each disc is cut
// back to its Voronoi cell less cfg.init_gap/2 on each side (periodic minimum
// image): the profile is tanh(min(r - |x - c_i|, d_V(x) - gap/2) / (sqrt 2 eps))
// with d_V the distance to the nearest bisector between c_i and another centre,
// so that no two cells start with phi > 0 at the same point. Otherwise plain
// discs (make_disc_cell). Cell i gets id i; with `keep` set, only the cells it
// accepts are built (a process's own cells; the cuts still see every disc).
std::vector<CellState> make_initial_cells(const std::vector<Disc>& discs, const SimConfig& cfg,
                                          const std::function<bool(int)>& keep = {});

}  // namespace cellfield::solver
