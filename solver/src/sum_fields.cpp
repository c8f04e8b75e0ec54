#include "cellfield/solver/sum_fields.hpp"

#include <omp.h>

#include <algorithm>

namespace cellfield::solver {

SumFields::SumFields(const io::Grid& g, int n_channels)
    : grid_(g), data_(n_channels, std::vector<double>(std::size_t(g.size()), 0.0)) {}

void SumFields::assemble(const std::vector<io::PatchPlacement>& patches,
                         const std::vector<std::vector<const double*>>& contributions) {
  const int nx = grid_.nx, ny = grid_.ny, nc = n_channels();
  const int n = int(patches.size());
#pragma omp parallel
  {
    // Rows [y0, y1) belong to this thread; every row adds cells in index order.
    const int nt = omp_get_num_threads(), t = omp_get_thread_num();
    const int y0 = int(std::int64_t(ny) * t / nt), y1 = int(std::int64_t(ny) * (t + 1) / nt);
    for (int c = 0; c < nc; ++c)
      std::fill(data_[c].begin() + std::size_t(y0) * nx, data_[c].begin() + std::size_t(y1) * nx, 0.0);
    for (int i = 0; i < n; ++i) {
      const auto& p = patches[i];
      for (int b = 0; b < p.h; ++b) {
        const int gy = p.global_y(b, grid_);
        if (gy < y0 || gy >= y1) continue;
        // The patch row maps to at most two contiguous runs of the grid row.
        const int gx0 = p.global_x(0, grid_);
        const int run1 = std::min(p.w, nx - gx0);
        for (int c = 0; c < nc; ++c) {
          double* row = data_[c].data() + std::size_t(gy) * nx;
          const double* src = contributions[c][i] + std::size_t(b) * p.w;
          for (int a = 0; a < run1; ++a) row[gx0 + a] += src[a];
          for (int a = run1; a < p.w; ++a) row[a - run1] += src[a];
        }
      }
    }
  }
  if (reduce)
    for (auto& d : data_) reduce(d.data(), d.size());
}

void SumFields::gather(int c, const io::PatchPlacement& p, double* out) const {
  const int nx = grid_.nx;
  const int gx0 = p.global_x(0, grid_);
  const int run1 = std::min(p.w, nx - gx0);
  for (int b = 0; b < p.h; ++b) {
    const double* row = data_[c].data() + std::size_t(p.global_y(b, grid_)) * nx;
    double* dst = out + std::size_t(b) * p.w;
    std::copy(row + gx0, row + gx0 + run1, dst);
    std::copy(row, row + (p.w - run1), dst + run1);
  }
}

void SumFields::gather_minus(int c, const io::PatchPlacement& p, const double* own, double* out) const {
  const int nx = grid_.nx;
  const int gx0 = p.global_x(0, grid_);
  const int run1 = std::min(p.w, nx - gx0);
  for (int b = 0; b < p.h; ++b) {
    const double* row = data_[c].data() + std::size_t(p.global_y(b, grid_)) * nx;
    const std::size_t off = std::size_t(b) * p.w;
    for (int a = 0; a < run1; ++a) out[off + a] = row[gx0 + a] - own[off + a];
    for (int a = run1; a < p.w; ++a) out[off + a] = row[a - run1] - own[off + a];
  }
}

}  // namespace cellfield::solver
