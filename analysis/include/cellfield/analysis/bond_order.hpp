#pragma once
// Bond order |psi6_i|, psi6_i = (1/n_i) sum_j exp(6 i theta_ij) over the
// neighbours j of cell i, theta_ij the angle of the (minimum-image) vector from
// the centre of mass of i to that of j. 1 for a perfect hexagonal arrangement,
// 0 for a cell without neighbours.
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/io/grid.hpp"

namespace cellfield::analysis {

std::vector<double> bond_order_psi6(const std::vector<Vec2>& centres, const std::vector<std::vector<int>>& neighbours,
                                    const io::Grid& grid);

}  // namespace cellfield::analysis
