#include <cmath>

#include "builtin.hpp"
#include "cellfield/solver/rng.hpp"
#include "stencils.hpp"

namespace cellfield::solver::models {

void init_two_fields(int i, CellState& cell, const ModelContext& ctx, const std::string& mode, double m,
                     double angle_factor) {
  // Counters from 2^40 up: disjoint from the step counters of any model noise.
  constexpr std::uint64_t kBase = 1ull << 40;
  if (!std::isfinite(cell.theta)) cell.theta = 2.0 * M_PI * uniform01(hash3(ctx.seed, std::uint64_t(i), ~0ull));
  const Field& phi = cell.patch.phi;
  Field& f1 = cell.fields[0];
  Field& f2 = cell.fields[1];
  const double a = angle_factor * cell.theta;
  for (Eigen::Index k = 0; k < phi.size(); ++k) {
    const double w = stencil::weight(phi[k]) * m;
    if (mode == "noise") {
      f1[k] = w * normal(ctx.seed, std::uint64_t(i), kBase + 2 * std::uint64_t(k));
      f2[k] = w * normal(ctx.seed, std::uint64_t(i), kBase + 2 * std::uint64_t(k) + 1);
    } else {
      f1[k] = w * std::cos(a);
      f2[k] = w * std::sin(a);
    }
  }
}

}  // namespace cellfield::solver::models
