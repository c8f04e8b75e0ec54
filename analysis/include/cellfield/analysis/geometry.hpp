#pragma once
// Per-cell geometry from a level-set patch: the phi = 0 contour (marching
// squares), area, perimeter, centre of mass, second-moment tensor, shape tensor
// S_i, aspect ratio and orientation. Works the same for smooth simulation
// fields and for +1/-1 label indicators.
#include <array>
#include <vector>

#include "cellfield/io/frame.hpp"

namespace cellfield::analysis {

using Vec2 = std::array<double, 2>;

// A closed polyline in physical, *unwrapped* coordinates (it may leave the
// periodic box; wrap with the grid when needed).
using Contour = std::vector<Vec2>;

struct CellGeometry {
  int label = 0;
  double area = 0;                        // h^2 * sum of io::cell_weight: the pixel count for labels
  double perimeter = 0;                   // total length of the phi = 0 contours
  Vec2 com{0, 0};                         // weighted centre of mass, wrapped into the box when periodic
  Vec2 com_unwrapped{0, 0};               // the same in the patch's unwrapped coordinates
  std::array<double, 3> moment{0, 0, 0};  // second moments (xx, xy, yy) about com, incl. h^2/12
  std::array<double, 2> shape{0, 0};      // S11, S12 of the traceless shape tensor (docs/analysis.md)
  double aspect_ratio = 1;                // sqrt(lambda_max / lambda_min) of `moment`
  double orientation = 0;                 // long axis of `moment`, radians in (-pi/2, pi/2], from +x toward +y
  bool on_border = false;                 // touches the image border or a wall (see border_margin)
};

struct CellShape {
  CellGeometry geometry;
  std::vector<Contour> contours;
  // Per contour, the index of the sample of each of its points (in order).
  std::vector<std::vector<int>> contour_samples;
  // Points on the phi = 0 crossings moved a quarter pixel into the cell, one per
  // crossed grid edge, physical coordinates wrapped into the box when periodic.
  // They feed the neighbour triangulation; the inward shift keeps the samples of
  // two touching cells apart.
  std::vector<Vec2> samples;
  // Per sample: the phi = 0 crossing it was moved from, and the inside end of
  // the crossed grid edge (same coordinates as the samples).
  std::vector<Vec2> crossings;
  std::vector<Vec2> inside_points;
  // phi is +1 / -1 only (a label mask): its boundary is the outline of its pixels.
  bool binary = false;
};

// Euclidean distance between the boundaries of two cells at their samples i
// (of a) and j (of b): for two label masks the distance between the pixel
// squares the samples belong to (sqrt(max(|dx| - h, 0)^2 + max(|dy| - h, 0)^2)
// of the pixel centres, so a gap of g empty pixels measures g in any
// direction); otherwise the distance between the phi = 0 crossings.
double boundary_gap(const CellShape& a, std::size_t i, const CellShape& b, std::size_t j, const io::Grid& grid);

// Marching squares on phi = 0; values outside the patch count as outside, so
// every contour closes. Saddles are resolved by the mean of the four corners.
std::vector<Contour> cell_contours(const io::CellRecord& cell, const io::Grid& grid);

// `border_margin` (length units): a cell whose inside (phi > 0) comes closer
// than this to the edge of a bounded grid, or to a pixel where
// frame.allowed == 0, is flagged on_border.
CellShape cell_shape(const io::CellRecord& cell, const io::Frame& frame, double border_margin);

// All cells of a frame, in frame order (parallel over cells, deterministic).
std::vector<CellShape> frame_shapes(const io::Frame& frame, double border_margin);

// Minimum-image displacement b - a on the frame's grid (plain difference when bounded).
Vec2 displacement(const Vec2& a, const Vec2& b, const io::Grid& grid);

}  // namespace cellfield::analysis
