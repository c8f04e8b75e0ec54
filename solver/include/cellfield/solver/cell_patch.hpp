#pragma once
// A cell's own piece of the domain: a square patch of L x L grid points that
// follows the cell's centre of mass. The patch owns its placement (unwrapped
// origin on the global grid) and the periodic index mapping; every per-cell
// field (phi, and model fields such as P or Q) lives on it.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "cellfield/io/grid.hpp"

namespace cellfield::solver {

using Field = Eigen::ArrayXd;  // L*L values, row-major: index b * L + a

class CellPatch {
 public:
  CellPatch() = default;
  CellPatch(int L, int ox, int oy) : phi(Field::Constant(L * L, -1.0)), L_(L), place_{ox, oy, L, L} {}

  int size() const { return L_; }
  const io::PatchPlacement& placement() const { return place_; }
  int index(int a, int b) const { return b * L_ + a; }
  int global_x(int a, const io::Grid& g) const { return place_.global_x(a, g); }
  int global_y(int b, const io::Grid& g) const { return place_.global_y(b, g); }
  // Physical coordinates of patch point (a, b), unwrapped.
  double x(int a, const io::Grid& g) const { return (place_.ox + a) * g.h; }
  double y(int b, const io::Grid& g) const { return (place_.oy + b) * g.h; }

  // Moves the patch by (dx, dy) grid points, shifting `fields` so that their
  // values stay at the same global positions. Points entering the patch take
  // the values that leave it on the opposite side (the far field is uniform).
  void shift(int dx, int dy, const std::vector<Field*>& fields, Field& scratch);
  void set_origin(int ox, int oy) {
    place_.ox = ox;
    place_.oy = oy;
  }

  Field phi;

 private:
  int L_ = 0;
  io::PatchPlacement place_;
};

}  // namespace cellfield::solver
