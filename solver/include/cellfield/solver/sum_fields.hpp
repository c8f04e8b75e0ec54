#pragma once
// Global sum fields (e.g. sum_j w(phi_j), sum_j B(phi_j)) on the whole grid,
// scattered from the cells' patches each step; each cell then reads
// "sum minus own" on its patch.
//
// Assembly is deterministic: the grid rows are split between threads and each
// row sums the cells in index order, so the result does not depend on the
// thread count. For a distributed run each rank assembles its own cells and the
// `reduce` hook (e.g. an MPI_Allreduce) completes the sum.
#include <functional>
#include <vector>

#include "cellfield/io/grid.hpp"

namespace cellfield::solver {

class SumFields {
 public:
  SumFields() = default;
  SumFields(const io::Grid& g, int n_channels);

  int n_channels() const { return int(data_.size()); }
  const std::vector<double>& channel(int c) const { return data_[c]; }

  // contributions[c][i]: cell i's patch array (L*L, row-major) for channel c.
  void assemble(const std::vector<io::PatchPlacement>& patches,
                const std::vector<std::vector<const double*>>& contributions);
  // out[b*w + a] = channel c at the global position of patch point (a, b).
  void gather(int c, const io::PatchPlacement& p, double* out) const;
  // out = channel c on the patch minus `own` (the "sum minus own" of a cell).
  void gather_minus(int c, const io::PatchPlacement& p, const double* own, double* out) const;

  // Completes a distributed sum in place (no-op for a single process).
  std::function<void(double* data, std::size_t n)> reduce;

 private:
  io::Grid grid_;
  std::vector<std::vector<double>> data_;
};

}  // namespace cellfield::solver
