#pragma once
// Radial and orthoradial velocity about a centre, averaged over angle, per
// radius bin and frame (kymographs), and the angular velocity of the monolayer.
// v_r = v . e_r, v_theta = v . e_theta with e_theta = e_r rotated by +90 degrees
// (from +x toward +y), so a counterclockwise rotation in the (x, y) frame has
// v_theta > 0. Bins [k dr, (k + 1) dr), reported at their centres; every finite
// grid point of the velocity field counts once (an area average).
#include <vector>

#include "cellfield/analysis/velocity_field.hpp"

namespace cellfield::analysis {

struct KymographRow {
  std::vector<double> v_r, v_theta;  // per bin, NaN where empty
  std::vector<long> n;               // grid points per bin
  std::vector<double> r_mean;        // mean radius of those points
};

struct Kymograph {
  Vec2 centre{0, 0};
  double dr = 1;
  std::vector<double> r;  // bin centres
  std::vector<double> time;
  std::vector<KymographRow> rows;  // one per frame added
};

class KymographBuilder {
 public:
  KymographBuilder(const Vec2& centre, double dr, double r_max);
  void add(const VectorField& v, double time);
  const Kymograph& result() const { return k_; }

 private:
  Kymograph k_;
};

// Least-squares rigid rotation about `centre`: Omega = sum r x v / sum |r|^2 over
// the cells with finite velocity (minimum-image r on periodic grids); NaN without any.
double angular_velocity(const std::vector<Vec2>& centres, const std::vector<Vec2>& velocities, const Vec2& centre,
                        const io::Grid& grid);

// The share of the cells' summed squared speed that this rigid rotation
// carries, Omega^2 sum |r|^2 / sum |v|^2 = (sum r x v)^2 / (sum |r|^2 sum |v|^2):
// 1 for a rigid rotation, 0 without any net rotation (Cauchy-Schwarz keeps it in
// [0, 1]); NaN without cells that move.
double rigid_rotation_fraction(const std::vector<Vec2>& centres, const std::vector<Vec2>& velocities,
                               const Vec2& centre, const io::Grid& grid);

}  // namespace cellfield::analysis
