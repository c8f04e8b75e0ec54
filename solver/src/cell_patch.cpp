#include "cellfield/solver/cell_patch.hpp"

namespace cellfield::solver {

void CellPatch::shift(int dx, int dy, const std::vector<Field*>& fields, Field& scratch) {
  if (dx == 0 && dy == 0) return;
  const int L = L_;
  auto roll = [&](Field& f) {
    scratch.resize(L * L);
    for (int b = 0; b < L; ++b) {
      const int sb = io::wrap_index(b + dy, L);
      for (int a = 0; a < L; ++a) scratch[b * L + a] = f[sb * L + io::wrap_index(a + dx, L)];
    }
    f.swap(scratch);
  };
  roll(phi);
  for (Field* f : fields) roll(*f);
  place_.ox += dx;
  place_.oy += dy;
}

}  // namespace cellfield::solver
