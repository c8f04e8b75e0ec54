#include "cellfield/solver/sum_fields.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"

namespace cellfield::solver {

SumFields::SumFields(const io::Grid& g, int n_channels) : SumFields(g, n_channels, Window{0, 0, g.nx, g.ny}) {}

SumFields::SumFields(const io::Grid& g, int n_channels, const Window& w)
    : grid_(g), win_(w), data_(n_channels, std::vector<std::int64_t>(std::size_t(w.w) * w.h, 0)) {}

int SumFields::local_x0(const io::PatchPlacement& p) const {
  return io::wrap_index(p.global_x(0, grid_) - win_.x0, grid_.nx);
}

int SumFields::local_y(const io::PatchPlacement& p, int b) const {
  return io::wrap_index(p.global_y(b, grid_) - win_.y0, grid_.ny);
}

void SumFields::assemble(const std::vector<io::PatchPlacement>& patches,
                         const std::vector<std::vector<const double*>>& contributions) {
  const int nx = grid_.nx, ny = grid_.ny, W = win_.w, H = win_.h, nc = n_channels();
  const int n = int(patches.size());
  // A window smaller than the grid must hold every patch whole.
  for (int i = 0; i < n; ++i) {
    const auto& p = patches[i];
    if ((W < nx && local_x0(p) + p.w > W) || (H < ny && local_y(p, 0) + p.h > H))
      throw Error(fmt::format("internal: a patch at ({}, {}) leaves its process's window", p.ox, p.oy),
                  ExitCode::internal);
  }
  bool bad = false;
#pragma omp parallel reduction(|| : bad)
  {
    // Window rows [y0, y1) belong to this thread (integer sums: the split does
    // not change the result).
    const int nt = omp_get_num_threads(), t = omp_get_thread_num();
    const int y0 = int(std::int64_t(H) * t / nt), y1 = int(std::int64_t(H) * (t + 1) / nt);
    for (int c = 0; c < nc; ++c)
      std::fill(data_[c].begin() + std::size_t(y0) * W, data_[c].begin() + std::size_t(y1) * W, 0);
    bool b_bad = false;
    for (int i = 0; i < n; ++i) {
      const auto& p = patches[i];
      const int lx0 = local_x0(p);
      // The patch row maps to at most two contiguous runs of the window row
      // (two only when the window is the whole periodic row).
      const int run1 = std::min(p.w, nx - lx0);
      for (int b = 0; b < p.h; ++b) {
        const int ly = local_y(p, b);
        if (ly < y0 || ly >= y1) continue;
        for (int c = 0; c < nc; ++c) {
          std::int64_t* row = data_[c].data() + std::size_t(ly) * W;
          const double* src = contributions[c][i] + std::size_t(b) * p.w;
          if (all_small(src, p.w)) {  // (the usual case: w and B are at most about 1)
            std::int64_t* r1 = row + lx0;
            for (int a = 0; a < run1; ++a) r1[a] += to_fixed_small(src[a]);
            for (int a = run1; a < p.w; ++a) row[a - run1] += to_fixed_small(src[a]);
            continue;
          }
          for (int a = 0; a < run1; ++a) {
            b_bad |= !(std::abs(src[a]) <= kLimit);
            row[lx0 + a] += to_fixed(src[a]);
          }
          for (int a = run1; a < p.w; ++a) {
            b_bad |= !(std::abs(src[a]) <= kLimit);
            row[a - run1] += to_fixed(src[a]);
          }
        }
      }
    }
    bad = bad || b_bad;
  }
  poisoned_ = bad;
  if (complete) complete(*this);
}

double SumFields::value(int c, int gx, int gy) const {
  if (poisoned_) return std::numeric_limits<double>::quiet_NaN();
  const int lx = io::wrap_index(gx - win_.x0, grid_.nx), ly = io::wrap_index(gy - win_.y0, grid_.ny);
  return from_fixed(data_[c][std::size_t(ly) * win_.w + lx]);
}

void SumFields::gather(int c, const io::PatchPlacement& p, double* out) const {
  if (poisoned_) {
    std::fill(out, out + std::size_t(p.w) * p.h, std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const int lx0 = local_x0(p);
  const int run1 = std::min(p.w, grid_.nx - lx0);
  for (int b = 0; b < p.h; ++b) {
    const std::int64_t* row = data_[c].data() + std::size_t(local_y(p, b)) * win_.w;
    double* dst = out + std::size_t(b) * p.w;
    for (int a = 0; a < run1; ++a) dst[a] = from_fixed(row[lx0 + a]);
    for (int a = run1; a < p.w; ++a) dst[a] = from_fixed(row[a - run1]);
  }
}

void SumFields::gather_minus(int c, const io::PatchPlacement& p, const double* own, double* out) const {
  if (poisoned_) {
    std::fill(out, out + std::size_t(p.w) * p.h, std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const int lx0 = local_x0(p);
  const int run1 = std::min(p.w, grid_.nx - lx0);
  for (int b = 0; b < p.h; ++b) {
    const std::int64_t* row = data_[c].data() + std::size_t(local_y(p, b)) * win_.w;
    const std::size_t off = std::size_t(b) * p.w;
    if (all_small(own + off, p.w)) {
      const std::int64_t* r1 = row + lx0;
      const double* o = own + off;
      double* d = out + off;
      for (int a = 0; a < run1; ++a) d[a] = from_fixed(r1[a] - to_fixed_small(o[a]));
      for (int a = run1; a < p.w; ++a) d[a] = from_fixed(row[a - run1] - to_fixed_small(o[a]));
      continue;
    }
    for (int a = 0; a < run1; ++a) out[off + a] = from_fixed(row[lx0 + a] - to_fixed(own[off + a]));
    for (int a = run1; a < p.w; ++a) out[off + a] = from_fixed(row[a - run1] - to_fixed(own[off + a]));
  }
}

}  // namespace cellfield::solver
