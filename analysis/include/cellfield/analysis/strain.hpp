#pragma once
// The strain rate around +1/2 defects, in each defect's own frame, averaged
// over defects (docs/defects-and-flow.md, "Strain rate around +1/2 defects").
// Local coordinates (xi, eta): eta along the defect's axis (tail-to-head = +eta,
// i.e. the head at eta > 0), xi = eta rotated by -90 degrees, so (xi, eta) is
// right-handed like (x, y). At each of n x n points of a box of side `box`
// centred on the core, E (bilinear in the global frame) is rotated into the
// local frame: E'_xy = e_xi . E . e_eta, E'_yy = e_eta . E . e_eta.
// A defect whose box holds a NaN (outside the velocity field) is skipped.
#include <vector>

#include "cellfield/analysis/defects.hpp"
#include "cellfield/analysis/velocity_field.hpp"
#include "cellfield/io/table.hpp"

namespace cellfield::analysis {

struct StrainMap {
  double box = 8;
  int n = 16;                         // points per side, at cell centres of an n x n division
  std::vector<double> coord;          // n coordinates (same for xi and eta), length units
  std::vector<double> exy, eyy, exx;  // row-major n x n: [i_eta * n + i_xi], means over defects
  long n_defects = 0;
};

class StrainAverager {
 public:
  StrainAverager(double box = 8, int n = 16);
  // Adds every +1/2 defect of `defects` with a finite axis; returns how many were used.
  int add(const StrainRate& e, const std::vector<Defect>& defects);
  StrainMap result() const;

 private:
  StrainMap sum_;
};

// The map as the table strain_map.csv: xi,eta,E_xy,E_yy,E_xx, one row per
// point, xi fastest.
io::Table strain_map_table(const StrainMap& m);
// The map as the file strain.h5 (docs/defects-and-flow.md): /E_xy, /E_yy,
// /E_xx (n x n, row = eta, column = xi), /coord (n), root attributes
// n_defects and box.
io::Hdf5Arrays strain_map_hdf5(const StrainMap& m);

}  // namespace cellfield::analysis
