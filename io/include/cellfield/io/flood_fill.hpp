#pragma once
// The 4-connected flood fill shared by the label images (regions between
// membrane pixels), the tiling neighbour relation (each cell's region
// connected to its interior) and the count of a phase field's pieces.
#include <algorithm>
#include <functional>
#include <utility>
#include <vector>

namespace cellfield::io {

// Visits the 4-connected region of the seed (a0, b0) on a w x h grid; the
// caller has already taken the seed. Each in-bounds 4-neighbour of a taken
// point is offered to take(a, b), which returns whether it belongs to the
// region and, when it does, marks it so that it is not taken twice. `stack`
// is scratch (kept by the caller to reuse its storage).
template <class Take>
void flood_fill4(int w, int h, int a0, int b0, Take&& take, std::vector<std::pair<int, int>>& stack) {
  stack.assign(1, {a0, b0});
  while (!stack.empty()) {
    const auto [x, y] = stack.back();
    stack.pop_back();
    for (const auto& [dx, dy] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
      const int a = x + dx, b = y + dy;
      if (a < 0 || b < 0 || a >= w || b >= h || !take(a, b)) continue;
      stack.push_back({a, b});
    }
  }
}

// The sizes (in points) of the 4-connected pieces of {v > level} on a w x h
// grid of row-major values, largest first; empty when no value is above it.
// The grid is not wrapped: a cell's patch keeps its cell clear of the edge.
template <class T>
std::vector<long> pieces_above(const T* v, int w, int h, T level) {
  std::vector<char> seen(std::size_t(w) * std::size_t(h), 0);
  std::vector<std::pair<int, int>> stack;
  std::vector<long> sizes;
  long n = 0;
  auto take = [&](int a, int b) {
    const std::size_t k = std::size_t(b) * std::size_t(w) + std::size_t(a);
    if (seen[k] || !(v[k] > level)) return false;
    seen[k] = 1;
    ++n;
    return true;
  };
  for (int b = 0; b < h; ++b)
    for (int a = 0; a < w; ++a)
      if (take(a, b)) {
        n = 1;
        flood_fill4(w, h, a, b, take, stack);
        sizes.push_back(n);
      }
  std::sort(sizes.begin(), sizes.end(), std::greater<>());
  return sizes;
}

}  // namespace cellfield::io
