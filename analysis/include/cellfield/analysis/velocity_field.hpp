#pragma once
// The velocity field v(x) of a monolayer on a regular grid: linear
// (barycentric) interpolation of cell velocities over the Delaunay
// triangulation of the cell centres (CGAL), periodic where the domain is (the
// triangulation then includes the periodic images of the centres near the
// edges). Grid points outside the convex hull of the centres (bounded domains),
// or where the frame's `allowed` mask is 0, are NaN.
// Derived fields by central differences: vorticity omega = d_x v_y - d_y v_x
// and the strain rate E = (grad v + grad v^T) / 2. A derivative that needs a
// NaN neighbour (or one beyond a bounded edge) is NaN.
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/io/grid.hpp"

namespace cellfield::analysis {

struct VectorField {
  io::Grid grid;               // the sampling grid (its spacing h, its periodicity)
  std::vector<double> vx, vy;  // row-major
};

// The sampling grid of spacing about `spacing` covering the frame grid: every
// s-th frame point, s = max(1, round(spacing / h)); on periodic grids s is
// lowered to the largest value that divides both nx and ny, so the sampling
// grid stays periodic.
io::Grid sampling_grid(const io::Grid& frame_grid, double spacing);

// `allowed`: optional mask on the *frame* grid (row-major, empty = all).
VectorField interpolate_velocity(const io::Grid& frame_grid, const io::Grid& sampling, const std::vector<Vec2>& centres,
                                 const std::vector<Vec2>& velocities, const std::vector<unsigned char>& allowed = {});

std::vector<double> vorticity(const VectorField& v);

struct StrainRate {
  io::Grid grid;
  std::vector<double> exx, exy, eyy;
};
StrainRate strain_rate(const VectorField& v);

}  // namespace cellfield::analysis
