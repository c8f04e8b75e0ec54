#pragma once
// Sum fields (e.g. sum_j w(phi_j), sum_j B(phi_j)) scattered from the cells'
// patches each step; each cell then reads "sum minus own" on its patch.
//
// The sums are kept in 64-bit fixed point (units of 2^-36), so that adding the
// contributions is exact: the result depends neither on the order of the cells
// nor on how they are split between threads or processes (docs/parallel.md,
// "Determinism"). A cell's own contribution is taken out in the same units, so
// "sum minus own" is exactly zero where no other cell is. A value that is not
// finite or exceeds 2^20 in magnitude poisons the assembly: every value read
// from it is then NaN (as a NaN would have spread in floating point).
//
// On one process the fields cover the whole grid. On several, each covers its
// process's window (solver/decomposition.hpp) and `complete` adds the halos
// into the neighbours' blocks and fills the halos back (HaloExchange).
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "cellfield/io/grid.hpp"
#include "cellfield/solver/decomposition.hpp"

namespace cellfield::solver {

class SumFields {
 public:
  static constexpr int kFractionBits = 36;
  static constexpr double kLimit = 1048576.0;  // 2^20

  SumFields() = default;
  SumFields(const io::Grid& g, int n_channels);                   // the whole grid
  SumFields(const io::Grid& g, int n_channels, const Window& w);  // a process's window

  int n_channels() const { return int(data_.size()); }
  const Window& window() const { return win_; }
  // Raw fixed-point values of channel c on the window (row-major w x h).
  std::vector<std::int64_t>& raw(int c) { return data_[c]; }
  bool poisoned() const { return poisoned_; }
  void set_poisoned(bool p) { poisoned_ = p; }

  // contributions[c][i]: cell i's patch array (L*L, row-major) for channel c.
  void assemble(const std::vector<io::PatchPlacement>& patches,
                const std::vector<std::vector<const double*>>& contributions);
  // Channel c as a double at grid point (gx, gy) (must lie in the window).
  double value(int c, int gx, int gy) const;
  // out[b*w + a] = channel c at the global position of patch point (a, b).
  void gather(int c, const io::PatchPlacement& p, double* out) const;
  // out = channel c on the patch minus `own` (the "sum minus own" of a cell).
  void gather_minus(int c, const io::PatchPlacement& p, const double* own, double* out) const;

  // Completes a distributed sum in place (unset for a single process).
  std::function<void(SumFields&)> complete;

 private:
  // Window-local column of the patch's first column and row of its row b.
  int local_x0(const io::PatchPlacement& p) const;
  int local_y(const io::PatchPlacement& p, int b) const;
  io::Grid grid_;
  Window win_;
  std::vector<std::vector<std::int64_t>> data_;
  bool poisoned_ = false;
};

// Fixed point of a sum-field value (round to nearest).
inline std::int64_t to_fixed(double v) {
  return std::int64_t(__builtin_llrint(v * double(std::int64_t(1) << SumFields::kFractionBits)));
}
// The same for |v| < kSmall = 2^15, without a library call (so that loops of
// it vectorise): adding and subtracting 1.5 2^52 rounds v 2^36 to the nearest
// integer, ties to even, in the default rounding mode, exactly as llrint does
// wherever |v 2^36| < 2^51. (This file's users are not built with -ffast-math,
// which would fold the two additions.)
constexpr double kSmall = 32768.0;
inline std::int64_t to_fixed_small(double v) {
  constexpr double magic = 6755399441055744.0;  // 1.5 2^52
  const double r = (v * double(std::int64_t(1) << SumFields::kFractionBits) + magic) - magic;
  return std::int64_t(r);
}
// Whether every value of src[0, n) is below kSmall in magnitude (and none NaN).
inline bool all_small(const double* src, int n) {
  bool ok = true;
  for (int a = 0; a < n; ++a) ok &= std::abs(src[a]) < kSmall;
  return ok;
}
inline double from_fixed(std::int64_t q) {
  return double(q) * (1.0 / double(std::int64_t(1) << SumFields::kFractionBits));
}

}  // namespace cellfield::solver
