#include "cellfield/solver/decomposition.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"

namespace cellfield::solver {

std::vector<int> Decomposition::cuts(int n, int parts) {
  std::vector<int> c(parts + 1);
  for (int k = 0; k <= parts; ++k) c[k] = int(std::int64_t(n) * k / parts);
  return c;
}

namespace {
// Whether `parts` blocks of an extent of n points each hold a halo and a
// block's window (block + 2 halo) fits in n without wrapping onto itself.
bool fits(int n, int parts, int halo) {
  if (parts == 1) return true;
  const int smallest = n / parts, largest = (n + parts - 1) / parts;
  return smallest >= halo && largest + 2 * halo <= n;
}
}  // namespace

Decomposition::Decomposition(const io::Grid& g, int patch, int n_ranks, std::array<int, 2> blocks)
    : grid_(g), halo_(halo_for(patch)) {
  if (n_ranks < 1) throw Error("internal: fewer than one process", ExitCode::internal);
  if (blocks[0] > 0 || blocks[1] > 0) {
    const int px = blocks[0], py = blocks[1];
    if (px < 1 || py < 1 || px * py != n_ranks)
      throw Error(fmt::format("--blocks {}x{}: the blocks must number the {} processes", px, py, n_ranks),
                  ExitCode::usage);
    if (!fits(g.nx, px, halo_) || !fits(g.ny, py, halo_))
      throw Error(fmt::format("--blocks {}x{}: the {}x{} grid does not split into blocks of at least {} points (half "
                              "a numerics.patch_size = {} plus 2) whose windows fit in the box",
                              px, py, g.nx, g.ny, halo_, patch),
                  ExitCode::usage);
    set_split(px, py);
    return;
  }
  long best_cost = std::numeric_limits<long>::max();
  int best = 0;
  for (int px = 1; px <= n_ranks; ++px) {
    if (n_ranks % px) continue;
    const int py = n_ranks / px;
    if (!fits(g.nx, px, halo_) || !fits(g.ny, py, halo_)) continue;
    // Halo points of the largest window (what one process receives per exchange).
    const long bw = (g.nx + px - 1) / px, bh = (g.ny + py - 1) / py;
    const long ww = px > 1 ? bw + 2 * halo_ : g.nx, wh = py > 1 ? bh + 2 * halo_ : g.ny;
    const long cost = ww * wh - bw * bh;
    if (cost < best_cost) best_cost = cost, best = px;
  }
  if (best == 0) {
    int usable = 1;
    for (int n = n_ranks - 1; n >= 1 && usable == 1; --n)
      for (int px = 1; px <= n; ++px)
        if (n % px == 0 && fits(g.nx, px, halo_) && fits(g.ny, n / px, halo_)) {
          usable = n;
          break;
        }
    throw Error(fmt::format("{} processes cannot split the {}x{} grid into blocks of at least {} points (half a "
                            "numerics.patch_size = {} plus 2) whose windows fit in the box; use at most {} processes "
                            "(mpirun -np), a larger box or a smaller patch",
                            n_ranks, g.nx, g.ny, halo_, patch, usable),
                ExitCode::usage);
  }
  set_split(best, n_ranks / best);
}

void Decomposition::set_split(int px, int py) {
  px_ = px;
  py_ = py;
  xs_ = cuts(grid_.nx, px_);
  ys_ = cuts(grid_.ny, py_);
  if (px * py == 1) halo_ = 0;
}

std::array<int, 4> Decomposition::block(int r) const {
  const int bx = r % px_, by = r / px_;
  return {xs_[bx], xs_[bx + 1], ys_[by], ys_[by + 1]};
}

Window Decomposition::window(int r) const {
  const auto b = block(r);
  // Along a split direction the block and its halos, else the whole extent.
  auto extent = [&](bool split, int lo, int hi, int n, int& start, int& size) {
    start = split ? lo - halo_ : 0;
    size = split ? hi - lo + 2 * halo_ : n;
  };
  Window w;
  extent(px_ > 1, b[0], b[1], grid_.nx, w.x0, w.w);
  extent(py_ > 1, b[2], b[3], grid_.ny, w.y0, w.h);
  return w;
}

int Decomposition::owner(double x, double y) const {
  if (px_ * py_ == 1) return 0;
  auto index = [](double v, double h, int n) {
    const long k = long(std::floor(v / h));
    return int(((k % n) + n) % n);
  };
  const int gx = index(x, grid_.h, grid_.nx), gy = index(y, grid_.h, grid_.ny);
  const int bx = int(std::upper_bound(xs_.begin(), xs_.end(), gx) - xs_.begin()) - 1;
  const int by = int(std::upper_bound(ys_.begin(), ys_.end(), gy) - ys_.begin()) - 1;
  return by * px_ + bx;
}

std::array<int, 4> Decomposition::neighbours(int r) const {
  const int bx = r % px_, by = r / px_;
  auto at = [&](int x, int y) { return ((y + py_) % py_) * px_ + (x + px_) % px_; };
  return {at(bx - 1, by), at(bx + 1, by), at(bx, by - 1), at(bx, by + 1)};
}

std::vector<int> Decomposition::adjacent(int r) const {
  const int bx = r % px_, by = r / px_;
  std::vector<int> out;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int q = ((by + dy + py_) % py_) * px_ + (bx + dx + px_) % px_;
      if (q != r && std::find(out.begin(), out.end(), q) == out.end()) out.push_back(q);
    }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace cellfield::solver
