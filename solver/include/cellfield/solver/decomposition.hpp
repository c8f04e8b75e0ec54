#pragma once
// The split of the periodic box into px x py blocks, one per process
// (docs/parallel.md). A process owns the cells whose centre of mass lies in its
// block; its sum fields live on a window, the block widened by a halo of
// `halo` points in each split direction (the whole extent in a direction that
// is not split), which holds every patch of every cell it owns.
#include <array>
#include <vector>

#include "cellfield/io/grid.hpp"

namespace cellfield::solver {

// A rectangle of grid points, [x0, x0 + w) x [y0, y0 + h) (x0, y0 may be
// negative or beyond the grid: positions are periodic).
struct Window {
  int x0 = 0, y0 = 0, w = 0, h = 0;
};

class Decomposition {
 public:
  Decomposition() = default;  // one process: one block, the whole grid
  // The split of `g` for n_ranks processes and patches of side `patch`: the
  // factorisation px * py = n_ranks whose halos are smallest among those where
  // every block is at least a halo wide and a window never wraps onto itself.
  // Throws cellfield::Error (naming the largest usable count) when none is.
  // blocks = {px, py} imposes the split (0 = chosen as above).
  Decomposition(const io::Grid& g, int patch, int n_ranks, std::array<int, 2> blocks = {0, 0});

  int px() const { return px_; }
  int py() const { return py_; }
  int n_ranks() const { return px_ * py_; }
  int halo() const { return halo_; }
  // Block of process r (r = by * px + bx): [x0, x1) x [y0, y1).
  std::array<int, 4> block(int r) const;
  Window window(int r) const;
  // The process owning a cell whose centre of mass is at (x, y) (length
  // units, unwrapped): the block of the grid point floor(x / h), floor(y / h).
  int owner(double x, double y) const;
  // Neighbours of process r: left, right, down, up (itself where the
  // direction is not split).
  std::array<int, 4> neighbours(int r) const;
  // The distinct other processes among the eight around r's block.
  std::vector<int> adjacent(int r) const;

  // Halo width for patches of side L: half a patch plus the two points a
  // cell's centre may be off its patch's centre between two re-centrings.
  static int halo_for(int patch) { return patch / 2 + 2; }

 private:
  static std::vector<int> cuts(int n, int parts);
  void set_split(int px, int py);
  io::Grid grid_;
  int px_ = 1, py_ = 1, halo_ = 0;
  std::vector<int> xs_{0, 0}, ys_{0, 0};
};

}  // namespace cellfield::solver
