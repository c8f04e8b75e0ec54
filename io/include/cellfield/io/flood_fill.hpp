#pragma once
// The 4-connected flood fill shared by the label images (regions between
// membrane pixels) and the tiling neighbour relation (each cell's region
// connected to its interior).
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

}  // namespace cellfield::io
