#include "cellfield/analysis/bond_order.hpp"

#include <cmath>
#include <complex>

namespace cellfield::analysis {

std::vector<double> bond_order_psi6(const std::vector<Vec2>& centres, const std::vector<std::vector<int>>& neighbours,
                                    const io::Grid& grid) {
  std::vector<double> out(centres.size(), 0.0);
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const auto& nb = neighbours[i];
    if (nb.empty()) continue;
    std::complex<double> sum{0, 0};
    for (int j : nb) {
      const Vec2 d = displacement(centres[i], centres[std::size_t(j)], grid);
      sum += std::polar(1.0, 6.0 * std::atan2(d[1], d[0]));
    }
    out[i] = std::abs(sum) / double(nb.size());
  }
  return out;
}

}  // namespace cellfield::analysis
