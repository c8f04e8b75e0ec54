#pragma once
// Topological defects of a nematic field on a grid, by two independent methods
// (docs/defects-and-flow.md):
//  - degenerate points: zeros of (S11, S12) of the piecewise-linear interpolant
//    on the two triangles of every grid plaquette; the charge is the sign of
//    delta = d_x S11 d_y S12 - d_y S11 d_x S12 (+1/2 where positive), as in the paper;
//  - winding: the director angle summed (steps wrapped into (-pi/2, pi/2])
//    counterclockwise around every plaquette, divided by 2 pi.
// For a piecewise-linear field both give the same plaquettes and charges; the
// tests cross-check them.
//
// Orientation (angles from +x toward +y in the frame of the grid):
//  - +1/2: `axis` points from the core to the head (the rounded end, where the
//    director is tangential), i.e. along -div Q;
//  - -1/2: `axis` is one of the three arms (directions in which the director is
//    radial), reduced to [0, 2 pi / 3).
// Both come from the first Fourier modes of S11 + i S12 on a circle around the
// core: f(phi) ~ c_1 e^{i phi} + c_{-1} e^{-i phi}; head = arg(c_1) + pi,
// arms = arg(c_{-1}) / 3 + 2 pi k / 3.
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/analysis/nematic_field.hpp"

namespace cellfield::analysis {

enum class DefectMethod { degenerate, winding };

struct Defect {
  Vec2 position{0, 0};  // length units, wrapped into the box when periodic
  double charge = 0;    // +0.5, -0.5 (winding may also give +-1)
  double axis = 0;      // radians, see above; NaN for other charges
  double delta = 0;     // degenerate points: delta at the zero; winding: 0
  int ix = 0, iy = 0;   // lower-left corner of the plaquette
};

struct DefectOptions {
  // Radius of the circle on which the orientation is measured, length units.
  // NaN = max(2 h, coarse_length / 2).
  double probe_radius = io::kNaN;
};

std::vector<Defect> find_defects(const NematicField& field, DefectMethod method, const DefectOptions& opts = {});

// Orientation of a defect of the given charge at `r` (see above), NaN when the
// circle leaves the valid region of a bounded grid.
double defect_axis(const NematicField& field, const Vec2& r, double charge, double probe_radius);

// Pairs a's defects with b's (same charge, within `tolerance`); the number of
// defects of either list without a partner.
int count_unmatched(const std::vector<Defect>& a, const std::vector<Defect>& b, const io::Grid& grid, double tolerance);

// Wraps an angle into (-pi, pi].
double wrap_angle(double a);

}  // namespace cellfield::analysis
