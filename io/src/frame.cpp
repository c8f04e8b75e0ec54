#include <algorithm>

#include "cellfield/io/frame.hpp"

namespace cellfield::io {

PhaseMaps phase_maps(const Frame& f) {
  const Grid& g = f.grid;
  PhaseMaps m;
  m.phi_sum.assign(std::size_t(g.size()), 0.0);
  m.label.assign(std::size_t(g.size()), -1);
  std::vector<double> best(std::size_t(g.size()), 0.5);
  for (const CellRecord& c : f.cells) {
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        if (!c.patch.inside(a, b, g)) continue;
        const double pt = std::clamp((1.0 + double(c.at(a, b))) / 2.0, 0.0, 1.0);
        if (pt <= 0) continue;
        const std::size_t k = c.patch.global_index(a, b, g);
        m.phi_sum[k] += pt;
        if (pt > best[k]) best[k] = pt, m.label[k] = c.label;
      }
  }
  return m;
}

}  // namespace cellfield::io
