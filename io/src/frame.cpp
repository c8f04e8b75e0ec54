#include <algorithm>

#include "cellfield/io/frame.hpp"
#include "cellfield/io/trajectory.hpp"

namespace cellfield::io {

CellWeight cell_weight(const CellRecord& cell) {
  const auto it = cell.far_value.find("phi");
  double far =
      it != cell.far_value.end() ? double(it->second) : far_field_value(cell.phi.data(), cell.patch.w, cell.patch.h);
  // A ring that is not at a far field (a patch filled by its cell, a label's
  // bounding box, NaN): the ideal -1.
  if (!(far >= -1.05 && far <= -0.9)) far = -1;
  far += kFarFieldMargin;
  return {far};
}

PhaseMaps phase_maps(const Frame& f) {
  const Grid& g = f.grid;
  PhaseMaps m;
  m.phi_sum.assign(std::size_t(g.size()), 0.0);
  m.label.assign(std::size_t(g.size()), -1);
  std::vector<double> best(std::size_t(g.size()), 0.5);
  for (const CellRecord& c : f.cells) {
    const CellWeight weight = cell_weight(c);
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        if (!c.patch.inside(a, b, g)) continue;
        const double pt = weight(double(c.at(a, b)));
        if (pt <= 0) continue;
        const std::size_t k = c.patch.global_index(a, b, g);
        m.phi_sum[k] += pt;
        if (pt > best[k]) best[k] = pt, m.label[k] = c.label;
      }
  }
  return m;
}

}  // namespace cellfield::io
