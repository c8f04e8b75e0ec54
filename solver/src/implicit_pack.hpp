#pragma once
// A cell's phi and its first nf model fields as one vector (the unknowns of the
// implicit step's fixed-point iteration), and back.
#include "cellfield/solver/cell_state.hpp"

namespace cellfield::solver {

inline void pack(const CellState& c, int nf, Field& x) {
  const Eigen::Index LL = c.patch.phi.size();
  x.resize(LL * (1 + nf));
  x.head(LL) = c.patch.phi;
  for (int q = 0; q < nf; ++q) x.segment(LL * (q + 1), LL) = c.fields[q];
}

inline void unpack(const Field& x, int nf, CellState& c) {
  const Eigen::Index LL = c.patch.phi.size();
  c.patch.phi = x.head(LL);
  for (int q = 0; q < nf; ++q) c.fields[q] = x.segment(LL * (q + 1), LL);
}

}  // namespace cellfield::solver
