#pragma once
// Frame / CellRecord: what one time point of a monolayer is, whoever made it.
//
// A simulation frame and a segmented microscopy image enter the analysis as the
// same thing: a grid, and for each cell a level-set patch `phi` on that grid
// (phi > 0 inside, phi < 0 outside, the membrane at phi = 0). The solver writes
// its smooth phase fields; a label image becomes, per label, a +1/-1 indicator on
// the label's bounding box plus a margin.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "cellfield/io/grid.hpp"

namespace cellfield::io {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct CellRecord {
  int label = 0;           // cell index (simulation) or image label
  PatchPlacement patch;    // where `phi` sits on the grid (unwrapped origin)
  std::vector<float> phi;  // patch.h rows of patch.w values: phi[b * patch.w + a]

  // Optional per-cell data (NaN where the producer does not know it).
  std::array<double, 2> com{kNaN, kNaN};       // unwrapped centre of mass, length units
  std::array<double, 2> velocity{kNaN, kNaN};  // centre-of-mass velocity, length/time
  std::array<double, 2> polarity{kNaN, kNaN};  // active direction (model dependent)
  double orientation = kNaN;                   // radians, model dependent (random: theta)

  // Further fields on the same patch (e.g. "Px", "Py" or "q1", "q2").
  std::map<std::string, std::vector<float>> fields;
  // Further per-cell numbers (e.g. "S11", "S12" of a shape tensor, "P_mean_x").
  std::map<std::string, double> scalars;
  // The value outside the stored box of a frame read from a compact
  // trajectory, per array ("phi" or a field's name): writing the frame again
  // keeps it, so that a frame copied (on --resume) is stored as it was, also
  // where its box reaches the patch's edge (docs/file-format.md). Empty for
  // frames made otherwise.
  std::map<std::string, float> far_value;

  float at(int a, int b) const { return phi[std::size_t(b) * patch.w + a]; }
};

struct Frame {
  Grid grid;
  double time = 0.0;
  long step = 0;
  int index = 0;       // frame number in its source
  std::string source;  // file name (for error messages)
  std::vector<CellRecord> cells;
  std::map<std::string, double> energy;  // energy of each term (simulations)
  // What the time stepping did since the previous frame (simulations; e.g.
  // "steps", "mean_tau", "mean_iterations"; docs/file-format.md).
  std::map<std::string, double> solver;
  // Optional mask of the domain: 1 where cells may live, 0 for walls / outside a
  // confinement (empty = everywhere allowed). Row-major nx * ny.
  std::vector<unsigned char> allowed;
  // Numeric parameters of the run that made the frame (simulations: every real
  // and integer key of the trajectory's resolved parameter block, dotted, e.g.
  // "physics.eps"; booleans as 0/1). Empty for images. The analysis computes the
  // model's interaction functions from these (docs/analysis.md).
  std::map<std::string, double> parameters;
};

// A point's weight in a cell's area, centre and moments and in the nematic
// field: phit = (1 + phi)/2 rescaled so that the patch's far field weighs 0,
// clamp((phi - f) / (1 - f), 0, 1), f = the far-field value of phi (the value
// the trajectory stored it with, else the median of the patch's outer ring;
// -1 when that is not within [-1.05, -0.9]) plus kFarFieldMargin, so that the far field's
// own small variations weigh nothing either (and a compact trajectory, which
// stores the far field within 0.01, gives the same weights as a full one). A
// label indicator weighs 0 and 1. Without it the far field of a conserved
// phase field (about -0.998) weighs a little everywhere in the patch, and the
// moments depend on the patch's size (docs/analysis.md, "The far field").
inline constexpr double kFarFieldMargin = 0.01;
struct CellWeight {
  double far = -1;
  // (A division, not a product with 1 / (1 - far): phi = 1 weighs exactly 1,
  // so that a label indicator's moments are those of its pixels, bit for bit.)
  double operator()(double phi) const { return std::clamp((phi - far) / (1.0 - far), 0.0, 1.0); }
};
CellWeight cell_weight(const CellRecord& cell);

// Two maps of a frame on its grid (row-major nx * ny), as `export-vtk` writes
// them (docs/vtk.md): phi_sum, the sum over the cells of the cell weight
// (cell_weight, phit from the far field up); label, the label of the cell with
// the largest weight where that exceeds 1/2, -1 where no cell's does (the first
// cell in frame order wins a tie). Patches wrap on periodic grids and are cut
// at the edges of others.
struct PhaseMaps {
  std::vector<double> phi_sum;
  std::vector<long> label;
};
PhaseMaps phase_maps(const Frame& f);

}  // namespace cellfield::io
