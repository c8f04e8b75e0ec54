#pragma once
// The sizes a cell's patch grows through (docs/numerics.md, "Grid and
// patches"): from a size L at least a fifth more, even, and one the map's
// solve takes: m x 2^k with m <= 16 for the multigrid map
// (PatchMultigrid::supports), else no prime factor above 7 (FFTW's fast sizes).
#include <cmath>

#include "multigrid.hpp"

namespace cellfield::solver {

// The smallest size a patch of L points may grow to: at least 1.2 L, even.
inline int growth_floor(int L) { return 2 * int(std::ceil(0.6 * L)); }

// Whether the map's solve takes patches of m points a side.
inline bool patch_size_supported(int m, bool multigrid) {
  if (multigrid) return PatchMultigrid::supports(m);
  for (int f : {2, 3, 5, 7})
    while (m % f == 0) m /= f;
  return m == 1;
}

// The next size of the ladder above L, at most `top`; 0 if there is none.
inline int next_patch_size(int L, bool multigrid, int top) {
  for (int m = growth_floor(L); m <= top; m += 2)
    if (patch_size_supported(m, multigrid)) return m;
  return 0;
}

}  // namespace cellfield::solver
