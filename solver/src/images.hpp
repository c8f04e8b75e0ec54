#pragma once
// The patch's periodic images (docs/numerics.md, "The patch's periodic
// images"). A cell's patch is periodic, so its field behaves as if copies of
// the cell sat at every multiple of the patch side L; in the paper's model,
// one field per cell on the whole box, the copies sit at multiples of the box.
// A cell that the Cahn-Hilliard flux moves (pushed by its neighbours or a
// wall, or carried less far than its advection would) is a dipole source of
// that flux, p = int x (dphi/dt)_CH, and a lattice of copies adds about the
// cell a uniform gradient of mu proportional to p / L^2 (the quadratic part of
// the lattice's Green's function), which changes every such motion by a share
// of the order of the cell's area over the patch's. The correction replaces
// the patch lattice's gradient by the box lattice's, as a jump of mu across
// the patch's seam: a source on its outermost rows and columns that sums to
// zero.
#include <array>

#include "cellfield/io/grid.hpp"
#include "cellfield/solver/cell_patch.hpp"

namespace cellfield::solver {

// The first moment of a change of phi over the patch, h^2 sum (x - x_c) d,
// x_c the patch's centre (the moment of a change that keeps int phi does not
// depend on x_c).
std::array<double, 2> first_moment(const Field& d, int L, double h);

// The quadratic part of the periodic Green's function of the Laplacian on an
// a x b lattice (x period a): G_per - ln r / (2 pi) = const - alpha_x x^2 -
// alpha_y y^2 + O(r^4). Returns {alpha_x, alpha_y}; both are 1 / (4 a^2) when
// a = b, and alpha_x + alpha_y = 1 / (2 a b) always.
std::array<double, 2> lattice_quadratic(double a, double b);

// The uniform field (mu per length, x and y) that the correction adds about
// the cell: -2 (alpha_patch - alpha_box) p per component, alpha_patch =
// 1 / (4 (L h)^2) for the square patch, alpha_box = lattice_quadratic(lx, ly),
// p the first moment of the Cahn-Hilliard part of dphi/dt; zero when the patch
// covers the box. In a square box: -p (1/(L h)^2 - 1/(lx ly)) / 2.
std::array<double, 2> image_field(const std::array<double, 2>& p, int L, const io::Grid& g);

// The correction is a jump of mu at the patch's seam, which a cell near the
// seam would feel itself: the factor applied to the field, 1 while the cell
// (phi > -0.9) stays `full_gap` points or more from the patch's edge, falling
// linearly to 0 at half of that; full_gap = 0: L/8 (numerics.image_taper = 0,
// the default).
double seam_taper(const Field& phi, int L, double full_gap = 0.0);

// Adds te times the 5-point Laplacian's source of that field's jump across
// the seam (+J / h^2 on the last column and row, -J / h^2 on the first,
// J = E L h) to the L x L array `out`.
void add_image_source(double* out, int L, double h, const std::array<double, 2>& field, double te);

}  // namespace cellfield::solver
