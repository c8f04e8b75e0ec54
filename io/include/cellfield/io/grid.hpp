#pragma once
// The uniform grid shared by the solver, the trajectory files and the analysis,
// and the periodic index mapping of a square or rectangular patch on it.
#include <cstddef>
#include <cstdint>

namespace cellfield::io {

// A uniform grid of nx x ny points with spacing h (physical length units).
// Point (ix, iy) sits at x = ix * h, y = iy * h. Row-major storage: iy is the
// slow index. For label images h is the pixel size.
struct Grid {
  int nx = 0;
  int ny = 0;
  double h = 1.0;
  bool periodic = true;

  double lx() const { return nx * h; }
  double ly() const { return ny * h; }
  std::int64_t size() const { return std::int64_t(nx) * ny; }
};

// Floor modulo: wraps any integer into [0, n).
inline int wrap_index(int i, int n) {
  int r = i % n;
  return r < 0 ? r + n : r;
}

// Placement of a patch of w x h points whose origin (lower-left point, index
// (0,0) of the patch) lies at *unwrapped* grid index (ox, oy). Unwrapped means
// ox may lie outside [0, nx): the patch follows its cell across periodic
// boundaries and the offset keeps count of the crossings. Mapping a patch point
// to the grid wraps (periodic) or reports out-of-range (bounded).
struct PatchPlacement {
  int ox = 0;
  int oy = 0;
  int w = 0;
  int h = 0;

  int global_x(int a, const Grid& g) const { return g.periodic ? wrap_index(ox + a, g.nx) : ox + a; }
  int global_y(int b, const Grid& g) const { return g.periodic ? wrap_index(oy + b, g.ny) : oy + b; }
  // Row-major index on the grid of patch point (a, b) (only where inside()).
  std::size_t global_index(int a, int b, const Grid& g) const {
    return std::size_t(global_y(b, g)) * std::size_t(g.nx) + std::size_t(global_x(a, g));
  }
  bool inside(int a, int b, const Grid& g) const {
    if (g.periodic) return true;
    const int x = ox + a, y = oy + b;
    return x >= 0 && x < g.nx && y >= 0 && y < g.ny;
  }
};

}  // namespace cellfield::io
